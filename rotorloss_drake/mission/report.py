"""What a mission reports: :class:`MissionReport`, the one schema of the
mission's report.  Its :meth:`MissionReport.to_dict` is what
``rotorloss mission --json`` prints (beside the outcome), what the campaign
turns into a row (``campaign/cases.py``) and what the figures read.

Every key is declared once, in :data:`FIELDS`, with its unit; the mission
writes the keys as it goes (route, flight, loss, replans, finish), and a key
that is not declared is a ``KeyError`` naming it, so a typo or a new key
cannot slip into the JSON unseen.  A key never written is left out.  The
mission reads nothing back from the report for its own decisions: the
guard and the phases get their inputs as arguments.
"""

from __future__ import annotations

from collections.abc import MutableMapping

import numpy as np

# key -> what it is, with its unit.  Grouped by the phase that writes it.
FIELDS = {
    # The healthy route (mission/route.py: prepare_route).
    "swing_library": "the swing library: track_yaw_offset_deg [deg], hover_excursion_m, "
                     "lateral_m, excursion_m [m]",
    "route_margin_m": "failure-aware clearance the route was planned with [m] (None: a "
                      "given route)",
    "route_candidates": "per leg, the route candidates: seed, margin_m [m], planned_exposure "
                        "[-], length_m [m]",
    "healthy_plan_nodes": "nodes of the healthy RRT_FLY tree [-]",
    "inspection": "the inspection points [[x, y], ...] [m]",
    "route": "the route's waypoints [[x, y], ...] [m]",
    "exposure": "fraction of the route's flight time in which a loss's predicted swing "
                "touches an obstacle [-]",
    "exposed_intervals_s": "those times, [[t0, t1], ...] [s]",
    "route_time_s": "the route flown once without failures [s]",
    "route_reached_goal": "did that flight reach the goal",
    "route_min_clearance_m": "its least clearance to pillars, boxes and walls [m]",
    "route_leg_times_s": "arrival time at each leg's end on that flight [s] (None: not "
                         "reached)",
    # Sensing and the guard among movers (mission/guard.py, guarded_flight.py).
    "sensed": "[{time [s], mover}] each time a mover came into range",
    "obstacle_replans": "the obstacle replans: time [s], success, nodes, planning_time_s [s], "
                        "path, candidate_exposures, ...",
    "obstacle_resumes": "times a held vehicle went on with its plan [s]",
    "turns_seen": "[{time [s], mover, at [x, y] [m]}] where a mover was seen to turn back "
                  "(planner.mover_turns)",
    "transition_evasions": "[{time [s], to [x, y] [m]}] hold-point moves in the transition",
    "flown_choices": "[{time, kind, index, flown, clear, static_m, moving_m, to}] the flown "
                     "checks' choices",
    "transition_hold": "the flown choice of the transition's hold point (None: none)",
    "flown_candidates": "candidate flights flown ahead in the mission [-]",
    "flown_budget_used": "was planner.flown_budget used up",
    "flown_budget_spent_s": "mission time it was used up, after which the straight-move model "
                            "alone decides [s] (None: never)",
    "evasions": "evasion moves [-]",
    "blocked_time_s": "time held for movers [s]",
    "min_clearance_moving_m": "least clearance of the hull to a mover where it was [m] (None: "
                              "no movers)",
    # The loss and the transition (mission/core.py, on_loss.py).
    "failure_in_exposure": "did the first loss fall inside an exposed interval",
    "detection": "what the detector decided on the flight that met the loss, once it held: "
                 "detector, detected_rotors, detected_faulty, detection_delay_s [s], "
                 "false_alarms [-], isolation_correct, estimated_health [-]",
    "on_loss": "what the damaged vehicle did: station, goal, continue or land",
    "inspection_visits": "[{point, time_s [s] or None}] the inspection points visited",
    "transition_excursion_m": "largest distance from the hold point in the transition [m]",
    "transition_min_clearance_m": "least clearance in the transition [m]",
    "predicted_clearance_m": "the swing library's predicted clearance of that transition [m]",
    "loss_predicted_clearance_m": "the predicted clearance of a loss from the state flown at "
                                  "the loss [m]",
    "loss_state_exposed": "was that state exposed (below planner.exposure_margin)",
    # After the loss: replans, landing (mission/core.py).
    "loss_targets": "the points flown to in turn after the loss [[x, y], ...] [m]",
    "loss_legs": "per target: target, success, nodes, message, note",
    "calibration_time_s": "the damaged case's FLY calibration [s] (a design step)",
    "tree_repair": "healthy_nodes, pruned, reused_as_guides of the repaired tree [-]",
    "root_matches_converged_hover": "did the replan's start match the case's converged hover "
                                    "(and by how much: position, velocity, rates, rotors, n)",
    "replan_nodes": "nodes of the damaged case's first RRT_FLY tree [-]",
    "replan_message": "its planner message",
    "delta_m": "the damaged case's delta [m]",
    "replan_path": "its waypoints [[x, y], ...] [m]",
    "segments_after_loss": "flight segments after the loss, guarded among movers [-]",
    "landing_target": "the landing spot aimed at [x, y] [m]",
    "landing_target_clearance_m": "its clearance to pillars, boxes and walls [m]",
    "landing_spot": "where the vehicle touched down [x, y] [m]",
    "touchdown_speed_m_s": "speed at touchdown [m/s]",
    "touchdown_vertical_speed_m_s": "vertical speed at touchdown [m/s]",
    # The finish (mission/core.py: finish).
    "replans": "[{time [s], reason}] every replan, obstacle or rotor_loss",
    "collision": "did the hull strike anything",
    "strike_time_s": "the first strike [s] (None: none)",
    "strike_with": "what it struck: pillar, box, wall, moving_obstacle or ground",
    "strike_mover": "the mover struck: {mover (index), turned_s_before (from its last turn "
                    "to the strike [s]; None: no turn), turn_deg}; None: no mover struck",
    "goal_error_m": "distance to the last target at the end [m]",
    "note": "why the mission ended as it did, where that needs saying",
}


# key -> the kind of its value (None is allowed for every key: not known).
_FLOAT = ("route_margin_m", "exposure", "route_time_s", "route_min_clearance_m",
          "blocked_time_s", "min_clearance_moving_m", "transition_excursion_m",
          "transition_min_clearance_m", "predicted_clearance_m", "loss_predicted_clearance_m",
          "calibration_time_s", "delta_m", "landing_target_clearance_m", "touchdown_speed_m_s",
          "touchdown_vertical_speed_m_s", "strike_time_s", "goal_error_m",
          "flown_budget_spent_s")
_INT = ("healthy_plan_nodes", "flown_candidates", "evasions", "replan_nodes",
        "segments_after_loss")
_BOOL = ("route_reached_goal", "flown_budget_used", "failure_in_exposure",
         "loss_state_exposed", "collision")
_STR = ("on_loss", "replan_message", "strike_with", "note")
_DICT = ("swing_library", "transition_hold", "tree_repair", "root_matches_converged_hover",
         "detection", "strike_mover")
KINDS = {**{k: float for k in _FLOAT}, **{k: int for k in _INT}, **{k: bool for k in _BOOL},
         **{k: str for k in _STR}, **{k: dict for k in _DICT}}
KINDS.update({k: list for k in FIELDS if k not in KINDS})


def _typed(key: str, value):
    """``value`` as its declared kind (numpy scalars and arrays made plain),
    or TypeError naming the key."""
    kind = KINDS[key]
    if value is None:
        return None
    if kind is float and isinstance(value, (int, float, np.integer, np.floating)) \
            and not isinstance(value, (bool, np.bool_)):
        return float(value)
    if kind is int and isinstance(value, (int, np.integer)) \
            and not isinstance(value, (bool, np.bool_)):
        return int(value)
    if kind is bool and isinstance(value, (bool, np.bool_)):
        return bool(value)
    if kind is list and isinstance(value, (list, tuple, np.ndarray)):
        return value.tolist() if isinstance(value, np.ndarray) else list(value)
    if isinstance(value, kind) and kind in (str, dict):
        return value
    raise TypeError(f"mission report key {key!r} = {str(value)[:60]!r} "
                    f"({type(value).__name__}): must be {kind.__name__} or None")


class MissionReport(MutableMapping):
    """The report of one mission (see the module doc): a mapping over the
    declared :data:`FIELDS`, in the order they were written, each value of
    its declared kind (:data:`KINDS`: float, int, bool, str, list, dict, or
    None); also read as attributes (``report.route_time_s``: None while
    unwritten)."""

    def __init__(self, values=()):
        self._values = {}
        self.update(values)

    def __setitem__(self, key, value):
        if key not in FIELDS:
            raise KeyError(f"mission report key {key!r}: not declared in "
                           "rotorloss_drake.mission.report.FIELDS")
        self._values[key] = _typed(key, value)

    def __getitem__(self, key):
        return self._values[key]

    def __getattr__(self, name):
        if name.startswith("_") or name not in FIELDS:
            raise AttributeError(f"mission report has no field {name!r} (see "
                                 "rotorloss_drake.mission.report.FIELDS)")
        return self._values.get(name)

    def __delitem__(self, key):
        del self._values[key]

    def __iter__(self):
        return iter(self._values)

    def __len__(self):
        return len(self._values)

    def __repr__(self):
        return f"MissionReport({self._values!r})"

    def to_dict(self) -> dict:
        """The keys written, as a plain dict (the CLI's JSON, the campaign's row)."""
        return dict(self._values)
