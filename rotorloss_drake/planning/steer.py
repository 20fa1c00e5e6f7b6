"""The planner's steering function: FLY(v, w) on the closed-loop diagram's own Simulator.

:class:`SimulatorSteer` is the two-point BVP solver the planner is given:
a FLY from a node is either a reused library flight or a fresh simulation
on the case's :class:`~rotorloss_drake.planning.flyer.ClosedLoopFlyer`.

:class:`FlyLibrary` reuses flights by the exact symmetries of the closed
loop: translation in the plane and rotation about the vertical (the
vehicle, drag, position loop and reduced-attitude loop are all invariant;
the nominal controller's yaw set-point is not, so the four-rotor case uses
translations only).  From the case's converged hover it flies, once, the
extension step epsilon in K directions for the calibrated horizon T; a FLY
from any node in that converged condition is then one of these real
closed-loop flights, rotated and shifted (checked against a fresh
simulation in tests/planning).  Any other start state (e.g. the spinning,
still-settling state at a mid-mission replan) is simulated directly.

Delta and T come from the measured closed loop (``FlyLibrary._calibrate``):
delta = max(min_delta, 4 x the residual error over the last 2 s of
``calibration_time`` s long epsilon-steps in ``calibration_directions``
directions); T = the longest settling time into delta, plus
``settle_margin``.
"""

import dataclasses as dc
import math

import numpy as np

from .. import cache, dynamics
from ..config import Config, dataclass_key
from ..roa.position_certify import certified_stop, flown_coordinates, position_certificate
from ..simulate import settling_time
from .batched_flyer import BatchedFlyer
from .flyer import ClosedLoopFlyer
from .rrt import SteerResult
from .symmetry import NodeState, relative_yaw, transform_state, transform_trajectory


@dc.dataclass
class Calibration:
    delta: float  # [m]
    horizon: float  # [s]
    residual_error: float  # [m] max |p - w| over the last 2 s of the calibration flights
    settling_time: float  # [s] longest settling into delta
    speed_bound: float  # [m/s]
    # delta "certified": library flights whose end state is inside the
    # certified set of their target (of all of them); -1 when simulated.
    certified_ends: int = -1


class FlyLibrary:
    """FLY by reuse of closed-loop flights from the converged hover (see module doc)."""

    # What a library is, once flown: kept in the persistent cache (rotorloss_drake.cache).
    _STATE = ("canonical", "angles", "calibration", "flights", "end_yaw", "period",
              "yaw_rate", "max_hold", "hold")

    def __init__(self, flyer: ClosedLoopFlyer, step: float, directions: int,
                 calibration_time: float):
        self.flyer = flyer
        self.step = float(step)
        self.rotations = bool(flyer.failed)  # the nominal yaw set-point breaks rotations
        # The flights read the whole configuration (the closed loop, the
        # planner's calibration settings), the case, the altitude and these.
        material = (dataclass_key(flyer.config), flyer.failed, flyer.altitude, self.step,
                    int(directions), float(calibration_time))
        state = cache.fetch("fly_library", material,
                            lambda: self._fly(int(directions), float(calibration_time)),
                            types=(NodeState, Calibration))
        for k in self._STATE:
            setattr(self, k, state[k])

    def _fly(self, directions: int, calibration_time: float) -> dict:
        """Fly the library (see the module doc); returns its state (``_STATE``)."""
        flyer = self.flyer
        planning = flyer.config.planner
        # The converged hover: fly the hover until settled, at the origin.
        status, _, node = flyer.simulate(flyer.hover_node((0.0, 0.0)), (0.0, 0.0),
                                         planning.converge_time)
        self.canonical = node
        # Calibration flights: epsilon in a few directions, long.
        self.angles = 2 * math.pi * np.arange(directions) / directions
        count = planning.calibration_directions
        steps = [(self.step * math.cos(a), self.step * math.sin(a))
                 for a in 2 * math.pi * np.arange(count) / count]
        flights = [(w, traj, end) for w, (_, traj, end) in
                   zip(steps, self._fly_many(steps, calibration_time))]
        self.calibration = self._calibrate(flights, planning)
        cert = certificate_of(flyer)
        stop = None if cert is None else certified_stop_for(flyer, cert)
        if stop is not None:
            self.calibration = self._calibrate_certified(flyer, cert, stop, planning)
        T = self.calibration.horizon
        # Library flights: the calibration flights cut at T; the node state at T
        # is recomputed by a flight of exactly T (ends at the same state).
        self.flights = []
        self.end_yaw = []
        inside = 0
        q0 = self.canonical.x[6:10]
        steps = [(self.step * math.cos(a), self.step * math.sin(a)) for a in self.angles]
        if stop is None:
            flown = self._fly_many(steps, T)
        else:  # each end is tested in the flyer's context: fly one, test it, then the next
            flown = (flyer.simulate(self.canonical, w, T) for w in steps)
        for w, (_, tr, end) in zip(steps, flown):
            if stop is not None:
                inside += int(in_certified_set(flyer, cert, (w[0], w[1], flyer.altitude)))
            self.flights.append((np.asarray(w), tr, end))
            # Yaw of the end state relative to the canonical hover: the
            # rotation about the vertical taking q0 to q_end (tilt unchanged).
            self.end_yaw.append(relative_yaw(q0, end.x[6:10]))
        if stop is not None:
            self.calibration = dc.replace(self.calibration, certified_ends=inside)
        self._init_hold(flyer)
        return {k: getattr(self, k) for k in self._STATE}

    def _fly_many(self, steps, horizon: float):
        """The flights from the converged hover to each of ``steps`` (xy)
        for ``horizon`` s, as :meth:`ClosedLoopFlyer.simulate` returns them:
        in batches of ``simulation.batch_size`` when the configuration can
        be batched (:class:`~rotorloss_drake.planning.batched_flyer.BatchedFlyer`), else one
        by one."""
        flyer = self.flyer
        size = min(int(flyer.config.simulation.batch_size), len(steps))
        if size < 2 or not BatchedFlyer.supports(flyer.config):
            return [flyer.simulate(self.canonical, w, horizon) for w in steps]
        batch = BatchedFlyer(flyer.config, flyer.failed, flyer.altitude, n=size)
        out = []
        for i in range(0, len(steps), size):
            part = steps[i:i + size]
            out += batch.simulate([self.canonical] * len(part), part, horizon)
        return out

    def _calibrate_certified(self, flyer, cert, stop, planning) -> Calibration:
        """delta "certified": delta is the certified set's extent in
        position; T the longest time the calibration steps take to enter
        the set (each flown until it does, at most
        ``certified_calibration_time``), plus ``settle_margin``."""
        settle = 0.0
        count = planning.calibration_directions
        for a in 2 * math.pi * np.arange(count) / count:
            w = (self.step * math.cos(a), self.step * math.sin(a))
            status, traj, _ = flyer.simulate(self.canonical, w,
                                             planning.certified_calibration_time, stop=stop)
            if status != "reached":
                raise ValueError(
                    f"planner.delta = certified: the calibration step to ({w[0]:.2f}, "
                    f"{w[1]:.2f}) m did not enter the certified set of rotors "
                    f"{','.join(map(str, flyer.failed)) or 'none'} lost within "
                    f"planner.certified_calibration_time = "
                    f"{planning.certified_calibration_time:g} s")
            settle = max(settle, float(traj[-1, 0]))
        return dc.replace(self.calibration, delta=cert.position_radius,
                          horizon=settle + planning.settle_margin, settling_time=settle)

    def _calibrate(self, flights, planning) -> Calibration:
        resid, settle = 0.0, 0.0
        for w, traj, _ in flights:
            t = traj[:, 0]
            e = np.hypot(traj[:, 1] - w[0], traj[:, 2] - w[1])
            resid = max(resid, float(np.max(e[t >= t[-1] - 2.0])))
        delta = max(planning.min_delta, planning.delta_residual_factor * resid)
        for w, traj, _ in flights:
            e = np.hypot(traj[:, 1] - w[0], traj[:, 2] - w[1])
            st = settling_time(traj[:, 0], e, delta)
            settle = max(settle, st if st is not None else traj[-1, 0])
        return Calibration(delta, settle + planning.settle_margin, resid, settle,
                           planning.speed_bound)

    def _init_hold(self, flyer):
        """The spinning hover as a relative equilibrium: waiting k controller
        periods only turns it about the vertical by ``yaw_rate * k * h``.
        ``yaw_rate`` [rad/s] is the world-frame yaw rate n . w of the
        converged hover; ``hold`` its own flight over the longest hold
        (rows t, x, y, z at the origin, heading 0) for the trajectory."""
        self.period = flyer.config.controller.period
        x = self.canonical.x
        n = dynamics.vertical_in_body(list(x[6:10]))
        self.yaw_rate = float(np.dot(n, x[10:13]))
        self.max_hold = 0
        self.hold = np.zeros((0, 4))
        if not (flyer.config.planner.exact_directions and self.rotations and self.period > 0
                and abs(self.yaw_rate) > 1e-6):
            return
        step = 2 * math.pi / len(self.angles)
        self.max_hold = int(math.ceil(step / (abs(self.yaw_rate) * self.period)))
        _, self.hold, _ = flyer.simulate(self.canonical, (0.0, 0.0),
                                         self.max_hold * self.period)

    def aim(self, node: NodeState, target_xy):
        """(library index j, hold samples k): the library flight and the hold
        before it whose direction, heading + yaw_rate k h + angle_j, comes
        nearest to the bearing of ``target_xy`` from the node's centre.  The
        error is at most half the yaw advance of one controller period (the
        hold is whole samples) where the hover spins, else half a library
        step (four rotors: translations only)."""
        center, psi = node.frame
        a = math.atan2(target_xy[1] - center[1], target_xy[0] - center[0])
        rel = a - (psi if self.rotations else 0.0)
        K = len(self.angles)
        best = None
        for k in range(self.max_hold + 1):
            r = rel - self.yaw_rate * k * self.period
            j = int(round(r / (2 * math.pi) * K)) % K
            err = abs(math.remainder(r - self.angles[j], 2 * math.pi))
            if best is None or err < best[2] - 1e-12:
                best = (j, k, err)
        return best[0], best[1]

    def nearest_direction(self, node: NodeState, target_xy) -> int:
        """The library index :meth:`aim` picks (without the hold)."""
        return self.aim(node, target_xy)[0]

    def reuse(self, node: NodeState, target_xy) -> SteerResult:
        """A hold of k controller periods at ``node`` (the hover turning on
        its own), then the library flight j, moved to ``node`` (see :meth:`aim`)."""
        center, psi = node.frame
        j, k = self.aim(node, target_xy)
        w, traj, end = self.flights[j]
        t_hold = k * self.period
        rot = (psi + self.yaw_rate * t_hold) if self.rotations else 0.0
        tr = transform_trajectory(traj, center, rot)
        tr[:, 0] += t_hold
        if k:
            hold = self.hold[self.hold[:, 0] < t_hold - 1e-9]
            tr = np.vstack([transform_trajectory(hold, center, psi), tr])
        x2, f2 = transform_state(end.x, end.filt, center, rot)
        c, s = math.cos(rot), math.sin(rot)
        new_center = (center[0] + c * w[0] - s * w[1], center[1] + s * w[0] + c * w[1])
        cost = float(np.hypot(*(x2[0:2] - node.x[0:2])))  # straight node-to-node length
        # The library flight's end is the converged hover yawed by the flight.
        new_psi = rot + self.end_yaw[j] if self.rotations else psi
        return SteerResult(True, x2[0:2].copy(), NodeState(x2, f2, (new_center, new_psi)), tr,
                           cost, "reached")


class SimulatorSteer:
    """The planner's steering function for one failure case."""

    def __init__(self, config: Config, failed=(), altitude=3.0, use_library=True):
        planning = config.planner
        self.flyer = ClosedLoopFlyer(config, failed, altitude)
        self.library = FlyLibrary(self.flyer, planning.rrt.step, planning.directions,
                                  planning.calibration_time)
        self.use_library = use_library
        cal = self.library.calibration
        self.delta, self.horizon, self.speed_bound = cal.delta, cal.horizon, cal.speed_bound
        # The FLY's stop: the delta-ball with the speed bound, or the certified set.
        cert = certificate_of(self.flyer)
        self.stop = ((self.delta, self.speed_bound) if cert is None
                     else certified_stop_for(self.flyer, cert))
        self.reuse_fraction = planning.reuse_step_fraction
        # "This state is the converged hover, moved" (see PlannerParams.match_*).
        self.match_tol = {"position": planning.match_position,
                          "velocity": planning.match_velocity,
                          "rates": planning.match_rates, "rotors": planning.match_rotors,
                          "n": planning.match_n}
        self.library_calls = 0
        self.simulated_calls = 0
        self._batch = None  # the BatchedFlyer of many(), sized to its largest round

    def root(self, xy) -> NodeState:
        """The converged hover at ``xy`` (a library frame: yaw 0)."""
        x, f = transform_state(self.library.canonical.x, self.library.canonical.filt, xy, 0.0)
        return NodeState(x, f, (tuple(xy), 0.0))

    def match(self, x, center_xy):
        """(matched, psi [rad], errors): is the plant state ``x`` (17,) the
        converged hover about ``center_xy`` [m] turned by the yaw ``psi``,
        within ``planner.match_*``?"""
        can = self.library.canonical
        psi = relative_yaw(can.x[6:10], x[6:10]) if self.library.rotations else 0.0
        x_ref, _ = transform_state(can.x, can.filt, center_xy, psi)
        n_ref = dynamics.vertical_in_body(list(x_ref[6:10]))
        n_act = dynamics.vertical_in_body(list(x[6:10]))
        err = {"position": float(np.linalg.norm(x[0:3] - x_ref[0:3])),
               "velocity": float(np.linalg.norm(x[3:6] - x_ref[3:6])),
               "rates": float(np.linalg.norm(x[10:13] - x_ref[10:13])),
               "rotors": float(np.max(np.abs(x[13:17] - x_ref[13:17]))),
               "n": float(np.linalg.norm(np.array(n_act) - n_ref))}
        return all(err[k] <= self.match_tol[k] for k in err), psi, err

    def as_library_node(self, node: NodeState, center_xy) -> NodeState:
        """``node`` with a library frame if it is the converged hover about
        ``center_xy`` up to a yaw rotation (then reused flights apply), else
        ``node`` unchanged.  The match is reported in ``self.last_match``."""
        ok, psi, err = self.match(node.x, center_xy)
        self.last_match = {"matched": ok, **err}
        if not ok:
            return node
        return NodeState(node.x, node.filt, (tuple(center_xy), psi))

    def predicted_node(self, x, center_xy, psi) -> NodeState:
        """A library node for a predicted plant state ``x`` that :meth:`match`
        accepted (the prediction has no filter state: the converged hover's,
        turned by ``psi`` and moved to ``center_xy``)."""
        can = self.library.canonical
        _, f = transform_state(can.x, can.filt, center_xy, psi)
        return NodeState(np.array(x, float), f, (tuple(center_xy), psi))

    def _reusable(self, node: NodeState, target_xy) -> bool:
        """A library flight applies: the node is a converged hover and the
        target a full extension step from its centre."""
        if not (self.use_library and node.frame is not None):
            return False
        d = math.hypot(target_xy[0] - node.frame[0][0], target_xy[1] - node.frame[0][1])
        return d >= self.reuse_fraction * self.library.step

    @staticmethod
    def _result(node: NodeState, flown) -> SteerResult:
        status, traj, end = flown
        cost = float(np.hypot(*(end.x[0:2] - node.x[0:2])))
        return SteerResult(status == "reached", end.x[0:2].copy(), end, traj, cost, status)

    def __call__(self, node: NodeState, target_xy) -> SteerResult:
        target_xy = np.asarray(target_xy, float)
        if self._reusable(node, target_xy):
            self.library_calls += 1
            return self.library.reuse(node, target_xy)
        self.simulated_calls += 1
        return self._result(node, self.flyer.simulate(node, target_xy, self.horizon,
                                                      stop=self.stop))

    def many(self, nodes, targets) -> list:
        """FLY from each of ``nodes`` to its target: library flights where
        they apply, the others simulated together in one batch
        (:class:`BatchedFlyer`; one by one when the configuration, or a
        certified stop, cannot be batched).  The same results as calling
        this steering function on each, to round-off."""
        targets = [np.asarray(w, float) for w in targets]
        out = [None] * len(nodes)
        todo = []
        for i, (node, w) in enumerate(zip(nodes, targets)):
            if self._reusable(node, w):
                self.library_calls += 1
                out[i] = self.library.reuse(node, w)
            else:
                todo.append(i)
        self.simulated_calls += len(todo)
        if len(todo) > 1 and not callable(self.stop) and BatchedFlyer.supports(self.flyer.config):
            fb = self._batch
            if fb is None or fb.n < len(todo):  # one diagram, grown to the largest round
                fb = self._batch = BatchedFlyer(self.flyer.config, self.flyer.failed,
                                                self.flyer.altitude, n=len(todo))
            flown = fb.simulate([nodes[i] for i in todo], [targets[i] for i in todo],
                                self.horizon, stop=self.stop)
        else:
            flown = [self.flyer.simulate(nodes[i], targets[i], self.horizon, stop=self.stop)
                     for i in todo]
        for i, f in zip(todo, flown):
            out[i] = self._result(nodes[i], f)
        return out

    def wait(self, node: NodeState, duration: float) -> SteerResult:
        """Hold at the node's set-point (its hover centre, else where it is)
        for ``duration`` [s]: the planner's wait.  From the converged hover
        (a library frame) the wait is the relative equilibrium itself, as in
        :meth:`FlyLibrary.reuse`'s hold - whole controller periods, the
        hover turned about the vertical by ``yaw_rate`` x the time, its place
        unchanged (checked against a simulated wait in tests/planning);
        from any other state it is simulated.  The end state keeps (or, once
        converged, gets) its library frame."""
        duration = float(duration)
        lib = self.library
        if self.use_library and node.frame is not None and lib.period > 0:
            center, psi = node.frame
            k = max(1, int(round(duration / lib.period)))
            t_hold = k * lib.period
            # Four rotors: translations only, the frame's heading stays 0.
            rot = psi + lib.yaw_rate * t_hold if lib.rotations else 0.0
            x2, f2 = transform_state(lib.canonical.x, lib.canonical.filt, center, rot)
            # The hover turns about the vertical through its centre (a residual
            # offset from the centre circles it).
            ts = np.append(np.arange(0.0, t_hold, 0.05), t_hold)
            a = psi + lib.yaw_rate * ts if lib.rotations else np.zeros_like(ts)
            p0 = lib.canonical.x[0:3]
            tr = np.column_stack([ts, center[0] + np.cos(a) * p0[0] - np.sin(a) * p0[1],
                                  center[1] + np.sin(a) * p0[0] + np.cos(a) * p0[1],
                                  np.full_like(ts, p0[2])])
            self.library_calls += 1
            return SteerResult(True, x2[0:2].copy(), NodeState(x2, f2, (center, rot)), tr, 0.0,
                               "reached")
        center = node.frame[0] if node.frame is not None else node.x[0:2]
        self.simulated_calls += 1
        status, traj, end = self.flyer.simulate(node, center, duration)
        kept = getattr(self, "last_match", None)  # the caller's record of its root
        end = self.as_library_node(end, center)
        if kept is not None:
            self.last_match = kept
        return SteerResult(status != "crashed", end.x[0:2].copy(), end, traj, 0.0,
                           "reached" if status != "crashed" else status)


def certificate_of(flyer: ClosedLoopFlyer):
    """The certified set of the flyer's case (persistent cache) when
    ``planner.delta`` is "certified", else None."""
    if flyer.config.planner.delta != "certified":
        return None
    return position_certificate(flyer.failed, flyer.config)


def certified_stop_for(flyer: ClosedLoopFlyer, cert):
    """The FLY's stop on entering ``cert``'s set of its target."""
    return certified_stop(cert, flyer.failed, flyer.config.controller.yaw_desired)


def in_certified_set(flyer: ClosedLoopFlyer, cert, target) -> bool:
    """Whether the flyer's context (a flight's end) is inside ``cert``'s set
    of ``target`` (3) [m]."""
    xt = flown_coordinates(cert, flyer.h, flyer.ctx, flyer.failed, target,
                           flyer.config.controller.yaw_desired)
    return float(xt @ cert.S @ xt) <= cert.level
