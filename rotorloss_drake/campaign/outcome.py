"""What a case's outcome is: ``recovered``, ``crashed``, ``not_settled`` or ``error``.

Single flights (the hold point is where the vehicle was at the failure):

- ``crashed``: ground contact of the hull (``FlightResult.crashed``: z below
  ``vehicle.radius``, the sphere the collision checks use), whatever else.
- With position control after the failure (one lost rotor, two opposing):
  ``recovered`` when the position error to the hold point has entered
  ``simulate.ERROR_BAND_M`` (0.3 m) and stayed inside it to the end of the
  flight, for at least ``recovery.settle_window`` s; else ``not_settled``.
- Without position control (three lost: ``position_control_feasible`` is
  False, the controller only holds or lowers the altitude):
  ``recovered`` when the vehicle has not touched the ground, has lost less
  than ``recovery.max_altitude_loss`` m of altitude since the failure, and
  at the end descends no faster than ``planner.safe_touchdown_speed`` (the
  touchdown speed a mission counts as a landing); else ``not_settled``.
- ``error``: the case raised (the message is in the row's ``error``).

Healthy flights (``failed: []``, no loss: the false-alarm cases of the
detection study): ``recovered`` when the hull never touched the ground and
the detector declared no rotor faulty, ``not_settled`` when it declared one
(a false alarm), else ``crashed``.

Missions: ``reached_goal`` and ``landed`` are ``recovered``, ``crashed``
(a strike on a pillar, a wall or the ground) is ``crashed``, and
``no_path`` (the vehicle holds safely but no path to the goal was found)
is ``not_settled``; the mission's own word is kept in ``mission_outcome``.
"""

OUTCOMES = ("recovered", "crashed", "not_settled", "error")
MISSION_OUTCOMES = {"reached_goal": "recovered", "landed": "recovered", "crashed": "crashed",
                    "no_path": "not_settled"}


def flight_outcome(*, crashed: bool, position_control: bool, settle_time_s,
                   flown_after_failure_s: float, altitude_lost_m, final_descent_speed: float,
                   settle_window: float, max_altitude_loss: float,
                   safe_descent_speed: float) -> str:
    """The outcome of a single flight (see the module docstring).

    ``settle_time_s``: time after the failure from which the error stays in
    the band (None: it never does); ``final_descent_speed``: -v_z at the
    end [m/s]."""
    if crashed:
        return "crashed"
    if position_control:
        if settle_time_s is not None and \
                flown_after_failure_s - settle_time_s >= settle_window - 1e-9:
            return "recovered"
        return "not_settled"
    if altitude_lost_m is not None and altitude_lost_m <= max_altitude_loss \
            and final_descent_speed <= safe_descent_speed:
        return "recovered"
    return "not_settled"


def healthy_outcome(*, crashed: bool, declared) -> str:
    """The outcome of a flight without a loss (see the module docstring);
    ``declared``: the rotors the detector declared faulty."""
    if crashed:
        return "crashed"
    return "not_settled" if declared else "recovered"


def mission_outcome(outcome: str) -> str:
    """The campaign outcome of a mission outcome (reached_goal, landed, crashed, no_path)."""
    try:
        return MISSION_OUTCOMES[outcome]
    except KeyError:
        raise ValueError(f"unknown mission outcome {outcome!r}") from None
