"""Planner parameters (dataclass with units), loadable from YAML."""

import dataclasses as dc

from .rrt import PlannerSettings


@dc.dataclass
class PlannerParams(PlannerSettings):
    """RRT_FLY settings (inherited: step, goal bias and tolerance, budgets,
    RRT*, seed) and FLY settings."""

    # Integrator accuracy of FLY simulations [-]: 1e-2 leaves a 3 s flight
    # unchanged to 1 mm against 1e-4 with 4.4x fewer derivative evaluations.
    integrator_accuracy: float = 1e-2
    # Smallest delta-ball radius [m]; the measured residual error rules when larger.
    min_delta: float = 0.1
    # Added to the measured settling time to form the FLY horizon T [s].
    settle_margin: float = 0.5
    # A FLY ends on entering the delta-ball with a filtered speed below this [m/s].
    speed_bound: float = 0.3
    # Directions of the reusable library flights [-], and their duration for
    # calibration [s]; time to let the hover converge first [s].
    directions: int = 16
    calibration_directions: int = 4
    calibration_time: float = 8.0
    converge_time: float = 6.0
    # Reuse flights by symmetry (True) or simulate every FLY (False).
    use_library: bool = True
    # After a failure on the route, the hold point retreats (within 1 m) to
    # keep this distance from the nearest pillar surface [m]: the vehicle
    # radius 0.25 m + about the measured single-loss swing at hover
    # (docs/planning.md, "The transition envelope").
    hold_clearance: float = 1.2
    # Levers of mission safety (docs/planning.md measures each): turn the
    # four-rotor heading so the swing axis lies along each leg; plan the
    # healthy route with the swing as extra clearance where the field allows;
    # let the hold point retreat from the walls as well as the pillars.
    track_yaw: bool = True
    failure_aware_route: bool = True
    hold_from_walls: bool = True
    # Hold after the spin-up and lambda ramp, before replanning [s].
    settle_after_transition: float = 2.0
    # Hover and land (three lost): the landing spot is the nearest point
    # within land_search_radius [m] whose hull keeps land_clearance [m] from
    # pillars and walls (the guidance pulls the vehicle there as it descends).
    land_clearance: float = 0.5
    land_search_radius: float = 2.0
    # Speed at ground contact counted as a landing [m/s].
    safe_touchdown_speed: float = 1.0
    # Failure-aware route: wall time per reduced-clearance tier before the
    # next, smaller one is tried [s]; the last tier has max_time.
    route_tier_time: float = 4.0
    # Healthy routes planned (planner seeds derived from the mission's); the
    # one of least exposure, estimated on its planned flight, is flown.
    route_candidates: int = 4
    # Longest healthy route flight measured for the exposure [s].
    max_route_time: float = 240.0
    # A route sample is exposed if some rotor's predicted swing keeps less
    # than this clearance from an obstacle [m] (covers the prediction error).
    exposure_margin: float = 0.05
    # Tree repair: probability of sampling a surviving node of the old tree [-].
    guide_bias: float = 0.3
    # Collision checks: largest gap between checked points of a flight [m].
    check_interval: float = 0.05
    # Extra clearance a planned edge must keep from obstacles [m]: covers the
    # measured deviation (<= 0.04 m) between chained reused flights and the
    # continuous execution of the plan.
    clearance_margin: float = 0.05

    def rrt_settings(self, seed: int = 0, goal_tolerance: float | None = None) -> PlannerSettings:
        """The planner's own settings, with this run's seed and goal tolerance."""
        fields = {f.name: getattr(self, f.name) for f in dc.fields(PlannerSettings)}
        fields.update(seed=seed, goal_tolerance=goal_tolerance or self.goal_tolerance)
        return PlannerSettings(**fields)

    def validate(self):
        for name in ("step", "max_time", "integrator_accuracy", "min_delta", "speed_bound",
                     "calibration_time", "converge_time", "check_interval"):
            v = getattr(self, name)
            if not v > 0:
                raise ValueError(f"planner.{name} = {v!r}: must be > 0")
        if not 0 <= self.goal_bias < 1:
            raise ValueError(f"planner.goal_bias = {self.goal_bias!r}: must be in [0, 1)")
        if self.max_iterations < 1 or self.directions < 4:
            raise ValueError("planner.max_iterations must be >= 1 and planner.directions >= 4")
