"""FLY by simulation, N flights at once: the batched twin of
:class:`rotorloss_drake.planning.flyer.ClosedLoopFlyer`."""

import copy
from typing import Optional, Sequence

import numpy as np
from pydrake.systems.analysis import ApplySimulatorConfig, Simulator
from pydrake.systems.framework import EventStatus

from ..batch import losses
from ..builders import build_batched_loop
from ..config import Config
from .symmetry import NodeState

STATUS = {"ground contact": "crashed", "arrived": "reached"}


class BatchedFlyer:
    """One diagram of ``n`` closed loops of lost rotors ``failed`` (already
    detected), and one Simulator, reused across calls.  Each flight is
    the flight :meth:`ClosedLoopFlyer.simulate` flies from the same node to
    the same target (same systems' laws, same integrator steps): the batch
    agrees with the single flights to round-off (tests/unit/test_batch.py).

    Scope: every vehicle flies the same failure case, already detected (no
    failure schedule, detector or switch inside); the sampled-data
    controller and the oracle's configuration, no sensors, a fixed step
    (:meth:`unsupported` says why a configuration cannot be batched).
    Each vehicle has its own start state, filter state and set-point, and
    stops on its own (ground contact, or the delta-ball with a speed bound).
    """

    def __init__(self, config: Config, failed=(), altitude: float = 3.0, n: int = 1):
        problem = self.unsupported(config)
        if problem:
            raise ValueError(f"a batched flight cannot fly this configuration: {problem}")
        if int(n) < 1:
            raise ValueError(f"batch size {n!r}: must be >= 1")
        self.config = config
        self.failed = tuple(sorted(failed))
        self.altitude = float(altitude)
        self.n = n = int(n)
        self.diagram, h = build_batched_loop(config, self.failed, n)
        self.plant, self.filter, self.setpoint = h.plant, h.filter, h.setpoint
        self.position, self.attitude, self.mixer = h.position, h.attitude, h.mixer
        self.hold, self.logger = h.hold, h.state_log
        self.sim = Simulator(self.diagram)
        ApplySimulatorConfig(copy.copy(config.simulation.simulator), self.sim)
        self.ctx = self.sim.get_mutable_context()
        self._radius = float(config.vehicle.radius)

    @staticmethod
    def unsupported(config: Config) -> Optional[str]:
        """Why ``config`` cannot be flown batched (None: it can): what no
        batched diagram flies (:func:`rotorloss_drake.batch.losses.unsupported`)."""
        return losses.unsupported(config)

    @classmethod
    def supports(cls, config: Config) -> bool:
        return cls.unsupported(config) is None

    def simulate(self, nodes: Sequence[NodeState], targets_xy, horizon: float, stop=None):
        """Fly each node of ``nodes`` (at most ``n``) toward its target
        ``targets_xy[j]`` [m] for at most ``horizon`` s; ``stop = (delta,
        v_max)`` ends a flight on entering the delta-ball of its target
        with a filtered speed below v_max.  Returns, per node, what
        :meth:`ClosedLoopFlyer.simulate` returns: (status, trajectory (K, 4:
        t, x, y, z), end NodeState).  Unused slots of the batch fly a copy
        of the first node and are not returned."""
        k = len(nodes)
        if not 1 <= k <= self.n:
            raise ValueError(f"{k} flights for a batch of {self.n}: must be 1 to {self.n}")
        if callable(stop):
            raise ValueError("a batched flight stops on (delta, v_max) only, not on a callable")
        n = self.n
        fill = list(nodes) + [nodes[0]] * (n - k)
        targets = np.asarray(targets_xy, dtype=float).reshape(-1, 2)
        if len(targets) != k:
            raise ValueError(f"{len(targets)} targets for {k} nodes")
        targets = np.vstack([targets, np.repeat(targets[:1], n - k, axis=0)])
        goal = np.column_stack([targets, np.full(n, self.altitude)]).T  # (3, n)
        X = np.column_stack([np.asarray(v.x, float) for v in fill])  # (17, n)
        F = np.column_stack([np.asarray(v.filt, float) for v in fill])  # (6, n)
        ctx = self.ctx
        ctx.SetTime(0.0)
        self.plant.GetMyContextFromRoot(ctx).SetContinuousState(X.ravel())
        self.filter.set_initial_output_value(self.filter.GetMyContextFromRoot(ctx), F.ravel())
        self.setpoint.get_mutable_source_value(
            self.setpoint.GetMyContextFromRoot(ctx)).set_value(goal.ravel())
        self.position.reset(self.position.GetMyContextFromRoot(ctx))
        self.attitude.reset(self.attitude.GetMyContextFromRoot(ctx))
        mctx = self.mixer.GetMyContextFromRoot(ctx)
        self.hold.SetVectorState(self.hold.GetMyContextFromRoot(ctx),
                                 self.mixer.GetOutputPort("rotor_speed_command").Eval(mctx))
        log = self.logger.FindMutableLog(ctx)
        log.Clear()
        pctx = self.plant.GetMyContextFromRoot(ctx)
        fctx = self.filter.GetMyContextFromRoot(ctx)
        ends = [None] * n  # (time, reason, x_end, filt_end)
        for j in range(k, n):
            ends[j] = "unused"
        target3 = goal
        d2 = v2 = None
        if stop is not None:
            d2, v2 = float(stop[0]) ** 2, float(stop[1]) ** 2
        floor = self._radius

        def monitor(_):
            x = pctx.get_continuous_state_vector().get_value().reshape(17, n)
            ground = x[2] < floor
            hit = ground.copy()
            if d2 is not None:
                e = x[0:3] - target3
                inside = np.einsum("ij,ij->j", e, e) < d2
                if inside.any():
                    f = self.filter.get_output_port().Eval(fctx).reshape(6, n)
                    hit |= inside & (np.einsum("ij,ij->j", f[3:6], f[3:6]) < v2)
            if hit.any():
                t = ctx.get_time()
                filt = fctx.get_continuous_state_vector().get_value().reshape(6, n)
                for j in np.flatnonzero(hit):
                    if ends[j] is None:
                        ends[j] = (t, "ground contact" if ground[j] else "arrived",
                                   x[:, j].copy(), filt[:, j].copy())
            if all(e is not None for e in ends):
                return EventStatus.ReachedTermination(self.plant, "all flights stopped")
            return EventStatus.DidNothing()

        self.sim.set_monitor(monitor)
        try:
            self.sim.Initialize()
            self.sim.AdvanceTo(float(horizon))
        finally:
            self.sim.clear_monitor()
        t_log, x_log = log.sample_times(), log.data()
        t_now = ctx.get_time()
        x_now = pctx.get_continuous_state_vector().CopyToVector().reshape(17, n)
        f_now = fctx.get_continuous_state_vector().CopyToVector().reshape(6, n)
        out = []
        for j in range(k):
            if ends[j] is None:
                t_end, reason, x_end, f_end = t_now, "time", x_now[:, j].copy(), f_now[:, j].copy()
            else:
                t_end, reason, x_end, f_end = ends[j]
            keep = t_log <= t_end + 1e-12
            t = t_log[keep]
            pos = x_log[[j, n + j, 2 * n + j]][:, keep]
            if len(t) == 0 or t[-1] < t_end - 1e-12:
                t = np.append(t, t_end)
                pos = np.column_stack([pos, x_end[0:3]]) if len(t) > 1 else x_end[0:3, None]
            traj = np.column_stack([t, pos.T])
            status = STATUS.get(reason, "timeout" if stop is not None else "done")
            out.append((status, traj, NodeState(x_end, f_end)))
        return out
