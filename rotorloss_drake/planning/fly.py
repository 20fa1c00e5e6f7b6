"""FLY(v, w): the closed-loop diagram's own Simulator as the two-point BVP solver.

:class:`ClosedLoopFlyer` owns one closed-loop diagram of a failure case and
one Drake ``Simulator``, reused across calls (time, state and setpoint are
reset; ``Initialize``; ``AdvanceTo`` with a monitor that stops on entering
the delta-ball of the target with a speed bound, or on ground contact).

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

Delta and T come from the measured closed loop (:meth:`FlyLibrary.calibrate`):
delta = max(min_delta, 4 x the residual error over the last 2 s of
``calibration_time`` s long epsilon-steps in ``calibration_directions``
directions); T = the longest settling time into delta, plus
``settle_margin``.
"""

import dataclasses as dc
import math
from typing import Optional

import numpy as np

from .. import dynamics
from ..builders import build_closed_loop, set_initial_conditions
from ..config import Config
from ..control.detector import FailureDetector
from ..failure_cases import port_label
from ..run import advance, arrived, ground_contact, start_simulator
from ..simulate import settling_time, start_state
from .rrt import SteerResult


@dc.dataclass
class NodeState:
    """The full state of the closed loop at a tree node."""

    x: np.ndarray  # plant state (17)
    filt: np.ndarray  # position/velocity filter state (6)
    # (center_xy, yaw) if this is the case's converged hover moved by the
    # symmetry (library flights apply), else None.
    frame: Optional[tuple] = None


def _yaw_quat(psi):
    return np.array([math.cos(psi / 2), 0.0, 0.0, math.sin(psi / 2)])


def _qmul(a, b):
    w1, x1, y1, z1 = a
    w2, x2, y2, z2 = b
    return np.array([w1 * w2 - x1 * x2 - y1 * y2 - z1 * z2, w1 * x2 + x1 * w2 + y1 * z2 - z1 * y2,
                     w1 * y2 - x1 * z2 + y1 * w2 + z1 * x2, w1 * z2 + x1 * y2 - y1 * x2 + z1 * w2])


def transform_state(x, filt, center_xy, psi):
    """Rotate a closed-loop state by ``psi`` about the vertical through the
    origin, then shift it by ``center_xy`` (x: plant 17, filt: 6)."""
    c, s = math.cos(psi), math.sin(psi)
    R = np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])
    shift = np.array([center_xy[0], center_xy[1], 0.0])
    x2 = np.array(x, dtype=float)
    x2[0:3] = R @ x[0:3] + shift
    x2[3:6] = R @ x[3:6]
    x2[6:10] = _qmul(_yaw_quat(psi), x[6:10])
    f2 = np.array(filt, dtype=float)
    f2[0:3] = R @ filt[0:3] + shift
    f2[3:6] = R @ filt[3:6]
    return x2, f2


def transform_trajectory(traj, center_xy, psi):
    """Rows (t, x, y, z) rotated by psi and shifted by center_xy."""
    c, s = math.cos(psi), math.sin(psi)
    out = traj.copy()
    out[:, 1] = c * traj[:, 1] - s * traj[:, 2] + center_xy[0]
    out[:, 2] = s * traj[:, 1] + c * traj[:, 2] + center_xy[1]
    return out


def _relative_yaw(q0, q1) -> float:
    """Yaw psi with q1 = yaw(psi) * q0, from the body x axes' headings.

    Exact when q1 is q0 turned about the vertical (a converged hover)."""
    R0 = np.array(dynamics.rotation_matrix(list(q0)))
    R1 = np.array(dynamics.rotation_matrix(list(q1)))
    # Compare the horizontal projection of a body axis that is not vertical.
    a0 = R0[:, 0] if abs(R0[2, 0]) < 0.9 else R0[:, 1]
    a1 = R1[:, 0] if abs(R0[2, 0]) < 0.9 else R1[:, 1]
    return math.atan2(a1[1], a1[0]) - math.atan2(a0[1], a0[0])


class ClosedLoopFlyer:
    """One closed-loop diagram + one Simulator for a failure case, reused."""

    def __init__(self, config: Config, failed=(), altitude: float = 3.0):
        self.config = config
        self.failed = tuple(sorted(failed))
        self.altitude = float(altitude)
        label = port_label(self.failed)
        self.diagram, self.h = build_closed_loop(config, initial_failed=self.failed,
                                                 goal=(0.0, 0.0, altitude), log=True,
                                                 name=f"fly_{label}")
        self.sim, self.ctx = start_simulator(config, self.diagram, self.h,
                                             self.hover_node((0.0, 0.0)).x)
        self._log = self.h.state_log.FindMutableLog(self.ctx)
        self.calls = 0
        self.sim_time = 0.0

    def hover_node(self, xy) -> NodeState:
        """The case's relaxed (or level) hover at ``xy``, at rest."""
        x = start_state(self.config, (xy[0], xy[1], self.altitude), self.failed)
        return NodeState(x, x[0:6].copy())

    def simulate(self, node: NodeState, target_xy, horizon: float, stop: Optional[tuple] = None):
        """Fly from ``node`` toward ``target_xy`` for at most ``horizon`` s.

        ``stop = (delta, v_max)`` ends the flight on entering the delta-ball of
        the target with a filtered speed below v_max.  Returns (status,
        trajectory (N, 4: t, x, y, z), end NodeState).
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
        if stop is not None:
            stops.append(arrived((target_xy[0], target_xy[1], self.altitude), stop[0], stop[1]))
        fl = advance(self.sim, self.h, horizon, stops, log=self._log)
        self.calls += 1
        self.sim_time += ctx.get_time()
        traj = np.column_stack([fl.trajectory.t, fl.trajectory.x[0:3].T])
        status = {"ground contact": "crashed", "arrived": "reached"}.get(
            fl.reason, "timeout" if stop is not None else "done")
        return status, traj, NodeState(fl.x_end, fl.filt_end)


@dc.dataclass
class Calibration:
    delta: float  # [m]
    horizon: float  # [s]
    residual_error: float  # [m] max |p - w| over the last 2 s of the calibration flights
    settling_time: float  # [s] longest settling into delta
    speed_bound: float  # [m/s]


class FlyLibrary:
    """FLY by reuse of closed-loop flights from the converged hover (see module doc)."""

    def __init__(self, flyer: ClosedLoopFlyer, step: float, directions: int,
                 calibration_time: float):
        self.flyer = flyer
        self.step = float(step)
        pp = flyer.config.planner
        self.rotations = bool(flyer.failed)  # the nominal yaw set-point breaks rotations
        # The converged hover: fly the hover until settled, at the origin.
        status, _, node = flyer.simulate(flyer.hover_node((0.0, 0.0)), (0.0, 0.0),
                                         pp.converge_time)
        self.canonical = node
        # Calibration flights: epsilon in a few directions, long.
        self.angles = 2 * math.pi * np.arange(directions) / directions
        flights = []
        for a in 2 * math.pi * np.arange(pp.calibration_directions) / pp.calibration_directions:
            w = (self.step * math.cos(a), self.step * math.sin(a))
            _, traj, end = flyer.simulate(self.canonical, w, calibration_time)
            flights.append((w, traj, end))
        self.calibration = self._calibrate(flights, pp)
        T = self.calibration.horizon
        # Library flights: the calibration flights cut at T; the node state at T
        # is recomputed by a flight of exactly T (ends at the same state).
        self.flights = []
        self.end_yaw = []
        q0 = self.canonical.x[6:10]
        for a in self.angles:
            w = (self.step * math.cos(a), self.step * math.sin(a))
            _, tr, end = flyer.simulate(self.canonical, w, T)
            self.flights.append((np.asarray(w), tr, end))
            # Yaw of the end state relative to the canonical hover: the
            # rotation about the vertical taking q0 to q_end (tilt unchanged).
            self.end_yaw.append(_relative_yaw(q0, end.x[6:10]))

    def _calibrate(self, flights, pp) -> Calibration:
        resid, settle = 0.0, 0.0
        for w, traj, _ in flights:
            t = traj[:, 0]
            e = np.hypot(traj[:, 1] - w[0], traj[:, 2] - w[1])
            resid = max(resid, float(np.max(e[t >= t[-1] - 2.0])))
        delta = max(pp.min_delta, 4.0 * resid)
        for w, traj, _ in flights:
            e = np.hypot(traj[:, 1] - w[0], traj[:, 2] - w[1])
            st = settling_time(traj[:, 0], e, delta)
            settle = max(settle, st if st is not None else traj[-1, 0])
        return Calibration(delta, settle + pp.settle_margin, resid, settle, pp.speed_bound)

    def frame_of(self, node: NodeState):
        return node.frame

    def nearest_direction(self, node: NodeState, target_xy) -> int:
        center, psi = node.frame
        a = math.atan2(target_xy[1] - center[1], target_xy[0] - center[0])
        rel = a - (psi if self.rotations else 0.0)
        k = int(round(rel / (2 * math.pi) * len(self.angles))) % len(self.angles)
        return k

    def fly(self, node: NodeState, target_xy) -> SteerResult:
        """The library flight closest in direction to ``target_xy``, moved to ``node``."""
        center, psi = node.frame
        k = self.nearest_direction(node, target_xy)
        w, traj, end = self.flights[k]
        rot = psi if self.rotations else 0.0
        tr = transform_trajectory(traj, center, rot)
        x2, f2 = transform_state(end.x, end.filt, center, rot)
        c, s = math.cos(rot), math.sin(rot)
        new_center = (center[0] + c * w[0] - s * w[1], center[1] + s * w[0] + c * w[1])
        cost = float(np.hypot(*(x2[0:2] - node.x[0:2])))  # straight node-to-node length
        # The library flight's end is the converged hover yawed by the flight.
        new_psi = psi + (self.end_yaw[k] if self.rotations else 0.0)
        return SteerResult(True, x2[0:2].copy(), NodeState(x2, f2, (new_center, new_psi)), tr,
                           cost, "reached")


class SimulatorSteer:
    """The planner's steering function for one failure case."""

    def __init__(self, config: Config, failed=(), altitude=3.0, use_library=True):
        pp = config.planner
        self.flyer = ClosedLoopFlyer(config, failed, altitude)
        self.library = FlyLibrary(self.flyer, pp.step, pp.directions, pp.calibration_time)
        self.use_library = use_library
        cal = self.library.calibration
        self.delta, self.horizon, self.speed_bound = cal.delta, cal.horizon, cal.speed_bound
        self.library_calls = 0
        self.simulated_calls = 0

    def root(self, xy) -> NodeState:
        """The converged hover at ``xy`` (a library frame: yaw 0)."""
        x, f = transform_state(self.library.canonical.x, self.library.canonical.filt, xy, 0.0)
        return NodeState(x, f, (tuple(xy), 0.0))

    # Tolerances for "this state is the converged hover, moved": position of
    # the hover centre [m], velocity [m/s], body rates [rad/s], rotor speeds
    # [rad/s], reduced attitude [-].
    MATCH_TOL = {"position": 0.05, "velocity": 0.1, "rates": 0.5, "rotors": 10.0, "n": 0.02}

    def as_library_node(self, node: NodeState, center_xy) -> NodeState:
        """``node`` with a library frame if it is the converged hover about
        ``center_xy`` up to a yaw rotation (then reused flights apply), else
        ``node`` unchanged.  The match is reported in ``self.last_match``."""
        can = self.library.canonical
        psi = _relative_yaw(can.x[6:10], node.x[6:10]) if self.library.rotations else 0.0
        x_ref, _ = transform_state(can.x, can.filt, center_xy, psi)
        n_ref = dynamics.vertical_in_body(list(x_ref[6:10]))
        n_act = dynamics.vertical_in_body(list(node.x[6:10]))
        err = {"position": float(np.linalg.norm(node.x[0:3] - x_ref[0:3])),
               "velocity": float(np.linalg.norm(node.x[3:6] - x_ref[3:6])),
               "rates": float(np.linalg.norm(node.x[10:13] - x_ref[10:13])),
               "rotors": float(np.max(np.abs(node.x[13:17] - x_ref[13:17]))),
               "n": float(np.linalg.norm(np.array(n_act) - n_ref))}
        ok = all(err[k] <= self.MATCH_TOL[k] for k in err)
        self.last_match = {"matched": ok, **err}
        if not ok:
            return node
        return NodeState(node.x, node.filt, (tuple(center_xy), psi))

    def __call__(self, node: NodeState, target_xy) -> SteerResult:
        target_xy = np.asarray(target_xy, float)
        if self.use_library and node.frame is not None:
            d = math.hypot(target_xy[0] - node.frame[0][0], target_xy[1] - node.frame[0][1])
            if d >= 0.9 * self.library.step:  # a full extension step
                self.library_calls += 1
                return self.library.fly(node, target_xy)
        self.simulated_calls += 1
        status, traj, end = self.flyer.simulate(node, target_xy, self.horizon,
                                                stop=(self.delta, self.speed_bound))
        cost = float(np.hypot(*(end.x[0:2] - node.x[0:2])))
        return SteerResult(status == "reached", end.x[0:2].copy(), end, traj, cost, status)


def node_speed(node: NodeState) -> float:
    return float(np.linalg.norm(node.filt[3:6]))


def node_reduced_attitude(node: NodeState):
    return dynamics.vertical_in_body(node.x[6:10].tolist())
