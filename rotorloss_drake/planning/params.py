"""Planner parameters (dataclass with units), loadable from YAML."""

import dataclasses as dc
from typing import List

from ..yamlio import check_number, short

# Upper limits of the planner's budgets (docs/input_contract.md): wall time
# of one plan [s] and samples of one plan [-].
MAX_PLAN_TIME = 3600.0
MAX_PLAN_ITERATIONS = 100_000
@dc.dataclass
class PlannerSettings:
    """RRT_FLY settings (units in comments)."""

    # Extension step epsilon [m].
    step: float = 1.0
    # Probability of sampling the goal [-].
    goal_bias: float = 0.15
    # The goal counts as reached within this distance [m] (the case's delta
    # is used if larger).
    goal_tolerance: float = 0.3
    # Budgets: iterations (samples) and wall time [s].
    max_iterations: int = 3000
    max_time: float = 60.0
    # RRT*: choose the cheapest parent within this radius [m] and rewire.
    rrt_star: bool = False
    star_radius: float = 2.0
    # After reaching the goal, RRT* keeps improving for this many iterations.
    star_extra_iterations: int = 150
    # Seed of the planner's numpy Generator (the command line's --seed wins).
    seed: int = 0


_RRT_FIELDS = {f.name for f in dc.fields(PlannerSettings)}
# Sources of the FLY's delta-ball (PlannerParams.delta).
DELTA_CHOICES = ("simulated", "certified")


@dc.dataclass
class PlannerParams:
    """RRT_FLY's own settings (``rrt``: the pure planner's step, goal bias
    and tolerance, budgets, RRT*, seed), FLY settings and the mission's."""

    # The pure planner's settings (PlannerSettings above).
    rrt: PlannerSettings = dc.field(default_factory=PlannerSettings)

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
    # RRT_FLY draws this many samples per round and flies the extensions
    # that need a simulation together, in one batched diagram
    # (planning/batched_flyer.py); 1: one extension per iteration, RRT_FLY
    # as before.  Plain RRT_FLY without waits only [-].
    extensions_per_round: int = 1
    # Aim reused FLYs of a spinning case at their sample's bearing: hold the
    # converged hover (a relative equilibrium: it only turns) for whole
    # controller periods, at most one library step, before the library
    # flight; its set-point's bearing is then met to half a period's yaw
    # advance (1.07 deg for one lost rotor; the end point within 1.7 deg,
    # measured) instead of half a library step (11.25 deg).
    # Off by default until the mission campaign has been flown with it
    # (docs/planning.md, "Exact extension directions").
    exact_directions: bool = False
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
    exposure_margin: float = 0.1
    # Tree repair: probability of sampling a surviving node of the old tree [-].
    guide_bias: float = 0.3
    # Collision checks: largest gap between checked points of a flight [m].
    check_interval: float = 0.05
    # Extra clearance a planned edge must keep from obstacles [m]: covers the
    # deviation between chained reused flights and the continuous execution
    # of the plan (measured in docs/planning.md).
    clearance_margin: float = 0.05
    # delta = max(min_delta, this x the calibration flights' residual error) [-].
    delta_residual_factor: float = 4.0
    # Where delta comes from: "simulated" (the calibration flights, above) or
    # "certified" (the certified region of attraction of the case's position
    # loop, rotorloss_drake.roa.position: a FLY ends once the full state is
    # inside it, delta is its extent in position; docs/planning.md).
    delta: str = "simulated"
    # With delta "certified": longest calibration flight into the set [s].
    certified_calibration_time: float = 40.0
    # A FLY of at least this fraction of the step from a converged hover is
    # a reusable library flight [-].
    reuse_step_fraction: float = 0.9
    # "This state is the case's converged hover, moved": tolerances on the
    # hover centre [m], velocity [m/s], body rates [rad/s], rotor speeds
    # [rad/s] and reduced attitude [-].
    match_position: float = 0.05
    match_velocity: float = 0.1
    match_rates: float = 0.5
    match_rotors: float = 10.0
    match_n: float = 0.02
    # Longest hover-and-land descent simulated [s].
    max_land_time: float = 30.0
    # Moving obstacles (docs/planning.md, "Moving obstacles").  The mission
    # simulates in chunks of sense_interval [s] and senses between them.
    sense_interval: float = 0.2
    # A sensed mover is predicted at constant velocity for this long [s].
    mover_horizon: float = 10.0
    # With remember_movers, a mover out of range is remembered until
    # mover_horizon after it was last seen, its radius growing by
    # mover_unseen_growth x its last-seen speed per second (it may have
    # turned; 2 contains every path at that speed; 0 keeps the last
    # prediction unwidened) [-], and absent where the vehicle is by what its
    # speed allows.  Off by default: on 36 case ids of the mover study it
    # ended 21 missions no_path against 6 and struck 8 against 10, at 2.3x
    # the wall time (docs/planning.md, "Movers out of sight").
    remember_movers: bool = False
    mover_unseen_growth: float = 1.0
    # With mover_reversal, a mover in range may also reverse at any instant
    # (a shuttle at the end of its run, which the vehicle cannot see): t s
    # after the sensing it is predicted anywhere on its line of travel
    # within speed x t of where it was seen, ahead or behind, instead of at
    # the one constant-velocity point (docs/planning.md, "Shuttles that
    # reverse").  Off by default: not measured on the mover study yet.
    mover_reversal: bool = False
    # How far ahead a reversal is predicted [s]: s seconds after the sensing
    # the mover is anywhere within speed x min(s, mover_reversal_horizon)
    # behind where it was seen (ahead it stays at speed x s).  The prediction
    # is refreshed at every sensing check, so a reversal seen later is
    # predicted from then on; what the cap leaves out is a reversal the
    # vehicle has not seen yet beyond this time.  The default, mover_horizon's
    # default, is the lever as session 11 built it (docs/planning.md,
    # "Session 18").
    mover_reversal_horizon: float = 10.0
    # Remember where a mover was seen to turn back (two sightings one check
    # apart with opposite velocities), and predict a mover in range heading
    # for such a point on its line to turn there and come back (a shuttle
    # between the ends it was seen at; rotorloss_drake.planning.movers).
    # Not combined with mover_reversal, which wins.  Off by default
    # (docs/planning.md, "Session 19").
    mover_turns: bool = False
    # Planned edges keep delta + mover_margin [m] beyond the hull from where a
    # predicted mover is within mover_time_tolerance [s] of the edge's time;
    # the running check of the remaining route uses half of each (hysteresis:
    # a fresh plan is not blocked at once).
    mover_margin: float = 0.3
    mover_time_tolerance: float = 1.5
    # On a blocked route the vehicle holds where it is (or evades, below)
    # and resumes its plan as soon as the plan is clear again; if it is not,
    # it replans once its state is the converged hover (library flights
    # apply) or after this long [s]; a failed replan is retried after a
    # further hold of this long.
    mover_hold_time: float = 3.0
    # At most this many obstacle replans per mission [-].  After them the
    # vehicle still senses and checks: it holds, evades and resumes its
    # last plan, but does not replan.
    max_obstacle_replans: int = 12
    # A held vehicle replans once its state is the converged hover (the
    # library's flights apply from it) or, failing that, after this long
    # since the hold began [s].  A replan from an unconverged root simulates
    # every FLY and mostly ends at mover_plan_flights with no path (cases 148
    # and 159 of the mover study: 11 such replans, none found a path;
    # docs/planning.md, "Session 17").  Default 3 s, the default
    # mover_hold_time, which set this wait before session 17.
    replan_unsettled_after: float = 3.0
    # Whether such a replan counts toward max_obstacle_replans when it
    # finds no path (True: every replan counts, as before).  In the 16
    # struck missions of the mover study's session-20 rows, 51 replans came
    # from a root that was not the converged hover and none found a path;
    # all 43 no_path missions ended at the cap (docs/planning.md, "Session
    # 21").  False: the cap counts the other replans only; the mission's
    # time limit (and max_blocked_time) still bound the flight [-].
    count_unsettled_failures: bool = True
    # Such a replan (the held vehicle not yet the converged hover) from the
    # converged hover its hold is predicted to reach: the hold flown ahead
    # by the same closed loop for up to this long [s] (before the loss, a new
    # hold leg without the failure schedule, as the flown candidates), the
    # plan starting at the first sense time where the flown state matches
    # the converged hover (match_*) and that hold keeps clear of the field
    # and the predictions; the vehicle holds until then, and library flights
    # apply from the root.  None found: the replan starts where the vehicle
    # is, as with 0 (off, as before).  On the mover study 141/16/43 became
    # 143/22/35 (goal/struck/no_path): off (docs/planning.md, "Session 22").
    settle_prediction_time: float = 0.0
    # Evasion: when a predicted mover threatens the hold point (or the
    # vehicle on a blocked route), the vehicle moves to the nearest point,
    # up to evade_distance [m] away on 16 headings, whose straight approach
    # at evade_speed [m/s] and hold keep clear of every prediction.
    evade_speed: float = 0.4
    evade_distance: float = 2.5
    # Holding for movers lengthens the mission's time limit by the time held,
    # by at most this much in all [s]; a vehicle still held when the limit
    # comes ends the mission as no_path (it holds safely, blocked).
    max_blocked_time: float = 120.0
    # Budget of one obstacle replan: FLYs simulated afresh [-] (a root that
    # is not the converged hover makes every FLY a simulation, ~0.2 s each
    # on this machine; reused library flights are not counted), so that a
    # mission flies the same on an idle or a loaded machine; and a wall-time
    # cap [s] that binds only on a very slow machine.
    mover_plan_flights: int = 10
    # Four-rotor obstacle replans: this many plans (derived seeds), the one
    # of least planned exposure flown (1: the first plan found) [-].
    replan_candidates: int = 3
    mover_plan_time: float = 20.0
    # Waiting as an action in the time-aware replans among movers: an
    # extension blocked only by a predicted mover is tried again after a wait
    # at its parent of each of these [s] in turn (the wait and the flight
    # after it checked at their own times; :mod:`.rrt`).  The plan's waits
    # are flown: the vehicle holds at the wait's waypoint until the planned
    # time.  Empty (the default): no waits, as before (docs/planning.md,
    # "Session 19").
    replan_waits: List[float] = dc.field(default_factory=list)
    # Flown candidates (docs/planning.md, "Flown manoeuvres"): every hold,
    # evasion and resume among movers is chosen among up to this many
    # candidates, each flown ahead by the closed loop from the current full
    # state for flown_preview_time [s] and checked, at the times it passes,
    # against the pillars, walls and predictions (0: the straight-move model
    # alone, as before) [-].
    # The flight is checked mover_hold_time + mover_time_tolerance in all:
    # flown_preview_time flown, then the rest held where the flight ends.
    flown_candidates: int = 4
    # When none of those passes (a hold or evasion with nothing clear in
    # flight), up to this many more candidates, next in the model's order,
    # are flown before the best of them is taken (0: none, as before;
    # docs/planning.md, "Session 13") [-].
    flown_candidates_blocked: int = 0
    # In that emergency a four-rotor vehicle ranks its extra candidates by
    # the straight-move model at this speed [m/s] and flies them with its
    # cruise limit (controller.position.cruise_speed) raised to it, so that
    # it can outrun a shuttle faster than its cruise; the leg taken flies at
    # that limit to its hold point.  0: the extra candidates at the cruise
    # limit, as before (off).  With flown_candidates_blocked 12 and 1 m/s, the
    # mover study's 141/16/43 (goal/struck/no_path) became 139/15/46 and the
    # fresh seeds' 40/0/9 became 39/2/8: off (docs/planning.md, "Session 23").
    emergency_cruise_speed: float = 0.0
    # The extra candidates of flown_candidates_blocked are flown by a damaged
    # vehicle too (true, as sessions 13-23 flew them); false: by a four-rotor
    # vehicle only, so that a damaged vehicle among shuttles chooses as at
    # the default code (docs/planning.md, "Session 24").
    emergency_damaged: bool = True
    # The candidates flown first come from this many heading sectors around
    # the vehicle in turn (the model's best of each sector, then its second,
    # ...), so that a straight-move model wrong in one direction (a race
    # across a mover's lane it cannot win in flight) does not spend every
    # flown candidate there (case 101 of the mover study, docs/planning.md
    # "Session 15"); 0 or 1: the model's order alone, as before [-].
    flown_candidate_sectors: int = 8
    flown_preview_time: float = 3.0
    # A held vehicle that the straight-move model finds threatened, but whose
    # flown check chose to stay, decides again after this long [s] (after
    # mover_hold_time if nothing was clear).
    flown_recheck_time: float = 1.0
    # At most this many candidate flights per mission; then the straight-move
    # model alone (reported as flown_budget_used) - a bounded wall time [-].
    flown_budget: int = 150
    # The failure transition: at the detection the hold point is chosen
    # among the retreat point and up to this many shifted points (rings of
    # transition_shift [m] on 8 headings), each flight of the transition flown
    # ahead for transition_preview_time [s]; the one keeping most clearance
    # of the pillars, walls and predicted movers is held.  Searched only when
    # the retreat point's flight comes within transition_search_clearance [m]
    # of something (0 candidates: the retreat point alone, as before) [-].
    transition_candidates: int = 8
    transition_shift: float = 0.6
    transition_preview_time: float = 4.0
    transition_search_clearance: float = 0.3
    # Among movers, once the transition holds, a hold point that the
    # straight-move model finds threatened by a predicted mover is moved by
    # that model (False, as before), or decided again by the transition's
    # flown search from the current state, at most every flown_recheck_time
    # (True, the default since session 20, with the two levers below:
    # docs/planning.md "Session 20", docs/reliability.md "The warehouse
    # mission campaign, all 200").
    transition_flown_evasion: bool = True
    # Holds and evasions among movers out of the movers' lanes: among the
    # candidate hold points of each straight-move group that the model
    # finds clear, those whose hull keeps delta + mover_margin from the
    # whole line each mover was seen moving along (a shuttle comes back
    # along it; :func:`.movers.lane_clearance`) come first, the flown check
    # still deciding among them.  On by default since session 20 (False:
    # the model's order alone, as before; docs/planning.md, "Session 20").
    hold_out_of_lanes: bool = True
    # The flown check of hold and evasion candidates among movers (not of
    # resumes, replans or the route) predicts each mover in range as a
    # shuttle that may reverse within this horizon [s]: s seconds after the
    # sensing it may be anywhere on its line from speed x min(s, horizon)
    # behind where it was seen to speed x s ahead (Prediction.reversal), so
    # that a hold is not taken in the lane just behind a shuttle, which the
    # shuttle sweeps again when it reverses at the end of its run (session
    # 28: 4 of the first 5 mover strikes re-flown came 0.95-2.54 s after the
    # struck shuttle reversed).  0: off (constant velocity, as before).
    hold_reversal_horizon: float = 0.0
    # Four rotors among movers: a flown hold or evasion has room for the
    # swing of a loss when the swing predicted from every 0.1 s of its
    # flight (the swing library, as the route's exposure) keeps
    # exposure_margin from the pillars, the walls and the movers'
    # predictions (True), or when its hull keeps the library's hover
    # excursion + clearance_margin from the pillars and walls (False, as
    # before).  On by default since session 20 (docs/planning.md,
    # "Session 20").
    flown_exposure: bool = True
    # The swing library also flies each single-rotor loss while braking (the
    # set-point at the vehicle, decelerating at kd v), and a loss's swing is
    # predicted between the cruise and the braking swing by the along-track
    # deceleration (0 at steady cruise, kd v braking); false: the cruise
    # swings alone, as before.  The static study's unpredicted strike (case
    # 147) and its two predicted ones (22, 206) were braking into a waypoint
    # (docs/planning.md, "Session 24: braking swings").
    brake_swings: bool = False

    def rrt_settings(self, seed: int = 0, goal_tolerance: float | None = None) -> PlannerSettings:
        """The planner's own settings, with this run's seed and goal tolerance."""
        return dc.replace(self.rrt, seed=seed,
                          goal_tolerance=goal_tolerance or self.rrt.goal_tolerance)

    def _field(self, name: str):
        """(dotted config name, value) of a field here or in ``rrt``."""
        if name in _RRT_FIELDS:
            return f"planner.rrt.{name}", getattr(self.rrt, name)
        return f"planner.{name}", getattr(self, name)

    def validate(self):
        """Raise ValueError naming the first bad field (finite, in range; NaN
        fails).  The budgets have upper limits so that no run is unbounded."""
        for name, hi in (("step", 100.0), ("goal_tolerance", 100.0), ("star_radius", 100.0),
                         ("min_delta", 100.0), ("speed_bound", 100.0),
                         ("check_interval", 10.0), ("safe_touchdown_speed", 100.0)):
            check_number(*self._field(name), 0.0, hi, lo_open=True)
        for name, hi in (("max_time", MAX_PLAN_TIME), ("route_tier_time", MAX_PLAN_TIME),
                         ("max_route_time", MAX_PLAN_TIME), ("calibration_time", 600.0),
                         ("converge_time", 600.0)):
            check_number(*self._field(name), 0.0, hi, lo_open=True,
                         unit="s")
        for name, hi in (("settle_margin", 600.0), ("settle_after_transition", 600.0)):
            check_number(*self._field(name), 0.0, hi, unit="s")
        for name in ("hold_clearance", "land_clearance", "land_search_radius",
                     "exposure_margin", "clearance_margin"):
            check_number(*self._field(name), 0.0, 100.0, unit="m")
        check_number(*self._field("goal_bias"), 0.0, 1.0, hi_open=True)
        check_number("planner.guide_bias", self.guide_bias, 0.0, 1.0)
        check_number(*self._field("max_iterations"), 1, MAX_PLAN_ITERATIONS,
                     integer=True)
        check_number(*self._field("star_extra_iterations"), 0,
                     MAX_PLAN_ITERATIONS, integer=True)
        check_number(*self._field("seed"), 0, 2**32 - 1, integer=True)
        check_number("planner.directions", self.directions, 4, 360, integer=True)
        check_number("planner.calibration_directions", self.calibration_directions, 1, 360,
                     integer=True)
        check_number("planner.route_candidates", self.route_candidates, 1, 64, integer=True)
        check_number("planner.extensions_per_round", self.extensions_per_round, 1, 256,
                     integer=True)
        if self.extensions_per_round > 1 and (self.rrt.rrt_star or self.replan_waits):
            raise ValueError(f"planner.extensions_per_round = {self.extensions_per_round}: "
                             "more than 1 needs plain RRT_FLY (planner.rrt.rrt_star false) "
                             "and no planner.replan_waits")
        check_number("planner.delta_residual_factor", self.delta_residual_factor, 0.0, 100.0,
                     lo_open=True)
        if self.delta not in DELTA_CHOICES:
            raise ValueError(f"planner.delta = {short(self.delta)}: must be one of "
                             f"{', '.join(DELTA_CHOICES)}")
        check_number("planner.certified_calibration_time", self.certified_calibration_time,
                     0.0, 600.0, lo_open=True, unit="s")
        check_number("planner.reuse_step_fraction", self.reuse_step_fraction, 0.0, 1.0,
                     lo_open=True)
        for name in ("match_position", "match_velocity", "match_rates", "match_rotors",
                     "match_n"):
            check_number(*self._field(name), 0.0, 1e3)
        check_number("planner.max_land_time", self.max_land_time, 0.0, 600.0, lo_open=True,
                     unit="s")
        for name, hi in (("sense_interval", 10.0), ("mover_horizon", 600.0),
                         ("mover_hold_time", 600.0), ("mover_plan_time", MAX_PLAN_TIME),
                         ("mover_reversal_horizon", 600.0),
                         ("replan_unsettled_after", 600.0)):
            check_number(f"planner.{name}", getattr(self, name), 0.0, hi, lo_open=True,
                         unit="s")
        check_number("planner.mover_time_tolerance", self.mover_time_tolerance, 0.0, 600.0,
                     unit="s")
        check_number("planner.hold_reversal_horizon", self.hold_reversal_horizon, 0.0, 600.0,
                     unit="s")
        check_number("planner.settle_prediction_time", self.settle_prediction_time, 0.0, 60.0,
                     unit="s")
        check_number("planner.mover_margin", self.mover_margin, 0.0, 100.0, unit="m")
        check_number("planner.mover_unseen_growth", self.mover_unseen_growth, 0.0, 10.0)
        check_number("planner.max_obstacle_replans", self.max_obstacle_replans, 0, 1000,
                     integer=True)
        check_number("planner.mover_plan_flights", self.mover_plan_flights, 1,
                     MAX_PLAN_ITERATIONS, integer=True)
        check_number("planner.replan_candidates", self.replan_candidates, 1, 64, integer=True)
        if not isinstance(self.replan_waits, (list, tuple)) or len(self.replan_waits) > 16:
            raise ValueError(f"planner.replan_waits = {short(self.replan_waits)}: must be a "
                             "list of at most 16 waits in seconds")
        for i, w in enumerate(self.replan_waits):
            check_number(f"planner.replan_waits[{i}]", w, 0.0, 600.0, lo_open=True, unit="s")
        check_number("planner.evade_speed", self.evade_speed, 0.0, 100.0, lo_open=True,
                     unit="m/s")
        check_number("planner.evade_distance", self.evade_distance, 0.0, 100.0, unit="m")
        check_number("planner.max_blocked_time", self.max_blocked_time, 0.0, 3600.0, unit="s")
        check_number("planner.flown_candidates", self.flown_candidates, 0, 64, integer=True)
        check_number("planner.flown_candidates_blocked", self.flown_candidates_blocked, 0, 256,
                     integer=True)
        check_number("planner.emergency_cruise_speed", self.emergency_cruise_speed, 0.0, 10.0,
                     unit="m/s")
        check_number("planner.flown_budget", self.flown_budget, 0, 100000, integer=True)
        check_number("planner.flown_candidate_sectors", self.flown_candidate_sectors, 0, 64,
                     integer=True)
        check_number("planner.transition_candidates", self.transition_candidates, 0, 64,
                     integer=True)
        for name in ("flown_preview_time", "transition_preview_time", "flown_recheck_time"):
            check_number(f"planner.{name}", getattr(self, name), 0.0, 60.0, lo_open=True,
                         unit="s")
        for name in ("transition_shift", "transition_search_clearance"):
            check_number(f"planner.{name}", getattr(self, name), 0.0, 10.0, unit="m")
        for name in ("rrt_star", "use_library", "track_yaw", "failure_aware_route",
                     "hold_from_walls", "remember_movers", "mover_reversal", "mover_turns",
                     "transition_flown_evasion", "hold_out_of_lanes", "flown_exposure"):
            label, value = self._field(name)
            if not isinstance(value, bool):
                raise ValueError(f"{label} = {short(value)}: must be true or false")
