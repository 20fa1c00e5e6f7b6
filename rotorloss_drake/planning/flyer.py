"""FLY by simulation: one closed-loop diagram of a failure case and one
Drake ``Simulator``, reused across calls (time, state and set-point reset;
``Initialize``; :func:`rotorloss_drake.run.advance` with stops on entering
the delta-ball of the target with a speed bound, or on ground contact)."""

import numpy as np

from ..builders import build_closed_loop, set_initial_conditions
from ..config import Config
from ..control.detector import FailureDetector
from ..failure_cases import port_label
from ..run import advance, arrived, ground_contact, start_simulator
from ..simulate import start_state
from .symmetry import NodeState


class ClosedLoopFlyer:
    """One closed-loop diagram + one Simulator for a failure case, reused."""

    def __init__(self, config: Config, failed=(), altitude: float = 3.0):
        self.config = config
        self.failed = tuple(sorted(failed))
        self.altitude = float(altitude)
        label = port_label(self.failed)
        self.diagram, self.h = build_closed_loop(config, initial_failed=self.failed,
                                                 goal=(0.0, 0.0, altitude), log="state",
                                                 name=f"fly_{label}")
        self.sim, self.ctx = start_simulator(config, self.diagram, self.h,
                                             self.hover_node((0.0, 0.0)).x)
        self._log = self.h.state_log.FindMutableLog(self.ctx)

    def hover_node(self, xy) -> NodeState:
        """The case's relaxed (or level) hover at ``xy``, at rest."""
        x = start_state(self.config, (xy[0], xy[1], self.altitude), self.failed)
        return NodeState(x, x[0:6].copy())

    def simulate(self, node: NodeState, target_xy, horizon: float, stop=None):
        """Fly from ``node`` toward ``target_xy`` for at most ``horizon`` s.

        ``stop = (delta, v_max)`` ends the flight on entering the delta-ball of
        the target with a filtered speed below v_max; a callable
        ``stop(handles, target (3))`` gives the stop condition instead (the
        certified set: :func:`rotorloss_drake.roa.position_certify.certified_stop`).
        Returns (status, trajectory (N, 4: t, x, y, z), end NodeState).
        """
        ctx = self.ctx
        ctx.SetTime(0.0)
        set_initial_conditions(self.diagram, self.h, ctx, node.x,
                               goal=(target_xy[0], target_xy[1], self.altitude), filt=node.filt)
        if self.failed:
            self.h.detector.set_detected(self.h.detector.GetMyContextFromRoot(ctx),
                                         self.h.designs[self.failed].case.health,
                                         FailureDetector.NEVER)
        self._log.Clear()
        stops = [ground_contact()]
        target = (target_xy[0], target_xy[1], self.altitude)
        if callable(stop):
            stops.append(stop(self.h, target))
        elif stop is not None:
            stops.append(arrived(target, stop[0], stop[1]))
        fl = advance(self.sim, self.h, horizon, stops, log=self._log)
        traj = np.column_stack([fl.trajectory.t, fl.trajectory.x[0:3].T])
        status = {"ground contact": "crashed", "arrived": "reached"}.get(
            fl.reason, "timeout" if stop is not None else "done")
        return status, traj, NodeState(fl.x_end, fl.filt_end)
