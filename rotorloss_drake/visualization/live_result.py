"""What a live flight reports: its events, its result and the measures of
``simulate`` for the flight since the last reset
(:mod:`rotorloss_drake.visualization.live`)."""

from __future__ import annotations

import dataclasses as dc
from typing import List

import numpy as np

from ..failure import RotorFailure
from ..failure_cases import FailureCase
from ..simulate import ERROR_BAND_M, loop_measures
from ..simulate import flight_measures as trajectory_measures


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
    m = trajectory_measures(t, x, goal, failures, ts, sat)
    m["crashed"] = bool(ground is not None and not ground[2])
    m.update(loop_measures(h, context, x[:, -1]))
    case = tuple(m["final_case"])
    m.update(failed=list(lost), goal=goal.tolist(),
             start=np.asarray(start, dtype=float).tolist())
    settled = bool(m["position_error"] <= ERROR_BAND_M)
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
