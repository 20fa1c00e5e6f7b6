"""What a live flight reports: its events, its result and the measures of
``simulate`` for the flight since the last reset
(:mod:`rotorloss_drake.visualization.live`)."""

from __future__ import annotations

import dataclasses as dc
from typing import List

import numpy as np

from .. import dynamics
from ..failure import RotorFailure
from ..failure_cases import FailureCase
from ..simulate import ERROR_BAND_M, settling_time


@dc.dataclass
class LiveEvent:
    """Something that happened in a live flight, at simulation ``time`` [s].

    ``kind``: "fail" (``rotors`` lost), "refused" (a failure with no
    controller), "ignored" (the rotor was already lost), "detected" (the
    controller switched to ``rotors`` lost), "fly_to_goal", "plan_requested",
    "plan_ready", "plan_failed", "plan_discarded", "waypoint", "arrived",
    "plan_aborted", "ground_contact", "reset", "stop".  ``source``:
    "button", "script" or "system".  ``wall_time`` [s since the epoch] is
    when it was applied; ``data`` holds kind-specific values (the goal, the
    touchdown speed, ...).
    """

    time: float
    kind: str
    source: str
    rotors: List[int] = dc.field(default_factory=list)
    message: str = ""
    wall_time: float = 0.0
    data: dict = dc.field(default_factory=dict)

    def to_dict(self) -> dict:
        out = {"time": round(self.time, 6), "kind": self.kind, "source": self.source,
               "rotors": list(self.rotors), "message": self.message,
               "wall_time": self.wall_time}
        out.update(self.data)
        return out


@dc.dataclass
class LiveResult:
    """What a live session flew.  ``t``, ``x``: the last flight (since the
    last reset), times [s] and plant states (17, N); ``metrics``: the
    measures ``simulate`` reports, of that flight, with ``outcome``."""

    t: np.ndarray
    x: np.ndarray
    health: List[RotorFailure]  # the last flight's losses (for a replay)
    events: List[LiveEvent]
    metrics: dict
    realtime_factor_achieved: float  # simulated / wall time while flying [-]
    wall_time_s: float  # wall time from the start of the clock to the end [s]
    started_wall_time: float  # when the clock started [s since the epoch]
    session_time_s: float  # simulated time plus time on the ground [s]
    resets: int

    def to_dict(self) -> dict:
        out = dict(self.metrics)
        out.update(realtime_factor_achieved=self.realtime_factor_achieved,
                   wall_time_s=self.wall_time_s, started_wall_time=self.started_wall_time,
                   session_time_s=self.session_time_s, resets=self.resets,
                   events=[e.to_dict() for e in self.events])
        return out


def flight_measures(h, context, t, x, ts, sat, failures, ground, start) -> dict:
    """The measures of ``simulate`` (:func:`~rotorloss_drake.simulate.simulate_flight`)
    of a live flight, against its final position set-point, and ``outcome``.

    ``h``: the ClosedLoopHandles; ``context``: the root context at the end;
    ``t``, ``x``: times [s] and plant states (17, N); ``ts``, ``sat``: the
    saturation log's times and flags (4, M); ``failures``: the RotorFailure
    applied in the flight; ``ground``: (time [s], speed [m/s], landed) of a
    ground contact or None; ``start``: the start (3,) [m].
    """
    def sub(system):
        return system.GetMyContextFromRoot(context)
    goal = h.setpoint.GetOutputPort("position_desired").Eval(sub(h.setpoint)).copy()
    lost = FailureCase.from_health(
        h.failure_schedule.GetOutputPort("rotor_health").Eval(sub(h.failure_schedule))).failed
    err = np.linalg.norm(x[0:3] - goal[:, None], axis=0)
    case = tuple(h.switch.active_case(sub(h.switch)))
    att = h.attitude_controllers[case]
    F = h.position_controller.GetOutputPort("force_desired").Eval(sub(h.position_controller))
    _, pt = att.phase(sub(att))
    R = np.array(dynamics.rotation_matrix(x[6:10, -1].tolist()))
    n = R.T @ (F / np.linalg.norm(F))
    flags = np.max(sat, axis=0) > 0.5 if sat.size else np.zeros(0, bool)
    sat_frac = 0.0
    if len(ts) >= 2 and ts[-1] > ts[0]:
        sat_frac = float(np.sum(np.diff(ts) * flags[:-1]) / (ts[-1] - ts[0]))
    m = {
        "final_position": x[0:3, -1].tolist(),
        "position_error": float(err[-1]),
        "error_band_m": ERROR_BAND_M,
        "settling_time": settling_time(t, err, ERROR_BAND_M),
        "min_altitude": float(np.min(x[2])),
        "crashed": bool(ground is not None and not ground[2]),
        "max_rotor_saturation": sat_frac,
        "reduced_attitude_error": float(np.linalg.norm(n - pt.n_bar)),
        "final_case": list(case),
        "thrust_margin": h.designs[case].thrust_margin,
        "position_control_feasible": h.position_controller.position_feasible(case),
        "duration_s": float(t[-1] - t[0]),
        "failed": list(lost),
        "goal": goal.tolist(),
        "start": np.asarray(start, dtype=float).tolist(),
    }
    if failures:
        tf = failures[0].time
        i0 = int(np.searchsorted(t, tf))
        if i0 < len(t):
            p0 = x[0:3, i0]
            hor = np.hypot(x[0, i0:] - p0[0], x[1, i0:] - p0[1])
            m.update(failure_time=tf, altitude_lost_m=float(p0[2] - np.min(x[2, i0:])),
                     horizontal_excursion_m=float(np.max(hor)))
            st = settling_time(t[i0:], err[i0:], ERROR_BAND_M)
            m["settling_time_after_failure"] = None if st is None else st - tf
    settled = bool(err[-1] <= ERROR_BAND_M)
    if ground is not None:
        m["outcome"] = "landed" if ground[2] else "crashed"
        m["touchdown_speed_m_s"] = ground[1]
    elif failures:
        # Caught: the controller of the lost set is active and the vehicle
        # is back within the error band of its set-point.
        m["outcome"] = "recovered" if settled and case == lost else "recovering"
    else:
        m["outcome"] = "hovering" if settled else "flying"
    return m
