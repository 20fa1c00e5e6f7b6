"""The mission: fly a route on four rotors, lose rotors in flight, switch,
replan from the current spinning state and reach the goal - or, with three
rotors lost, hover and land (see :mod:`.core` for the phases).

Modules: :mod:`.route` (the failure-aware healthy route and its exposure),
:mod:`.phases` (the unguarded closed-loop phases), :mod:`.guard` (sensing,
hold, evade, resume and replans among moving obstacles), :mod:`.strikes`
(what the flight touched) and :mod:`.core` (:func:`run_mission`)."""

from .core import MissionResult, run_mission
from .phases import hold_point, landing_spot
from .route import RoutePlan, prepare_route, yaw_offset
from .strikes import first_strike

__all__ = ["MissionResult", "run_mission", "hold_point", "landing_spot", "RoutePlan",
           "prepare_route", "yaw_offset", "first_strike"]
