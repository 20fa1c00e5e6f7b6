"""The mission: fly a route on four rotors, lose rotors in flight, switch,
replan from the current spinning state (repairing the tree) and reach the
goal - or, with three rotors lost, hover and land.

Phases (one Drake closed-loop simulation each, handing the full state on):

0. Failure-aware route: the healthy RRT_FLY plan keeps, where the field
   allows, the measured sideways swing of a loss (:mod:`.envelope`) as extra
   clearance, tried in tiers (full swing, half, the plain margin).  The
   route is flown once without failures and its *exposure* computed: the
   fraction of flight time in which some rotor's predicted swing would
   touch an obstacle.
A. Route: the healthy vehicle flies the route (the solution of a healthy
   RRT_FLY plan, or ``world.route``) stop-and-go, at the four-rotor cruise
   speed, its heading turned so the swing axis lies along each leg.  The
   failures strike; the
   detector reports them after its delay; the set-point freezes where the
   vehicle is (``hold_on_failure``) while the controller switches and spins
   up (``controller.transition``), then settles.  The hold point retreats
   from pillars and walls (``planner.hold_clearance``).
B. Replan (position control feasible): RRT_FLY for the damaged case from the
   current state, with the case's own delta.  Tree repair: the healthy tree's
   branches whose flown edges come closer to a pillar than the damaged
   case's delta + clearance margin are pruned (the damaged vehicle cannot fly
   them as closely); the surviving nodes guide the new tree's sampling.
   Then the plan is flown in one continuous simulation.
B'. Hover and land (three lost): descend at ``land_speed`` where the vehicle
   is (no horizontal control) to ground contact; the touchdown speed and the
   clearance to the pillars decide ``landed`` or ``crashed``.
"""

import dataclasses as dc
import time
from typing import List, Sequence

import numpy as np

from .. import dynamics
from ..config import Config, flown_config
from ..envelope import in_intervals
from ..failure import RotorFailure
from ..failure_cases import FailureCase, check_no_adjacent_stage
from ..geometry import densify
from ..planning.execute import execute
from ..planning.planner import (
    plan_case,
    plan_waits,
    prune_tree,
    steer_for,
    waypoint_releases,
    waypoint_targets,
)
from ..planning.symmetry import NodeState
from ..planning.world import World
from ..run import resample
from .guard import Guard
from .guarded_flight import fly_guarded
from .on_loss import (
    LOSS_TIME_FACTOR,
    LOSS_TIME_SLACK_S,
    loss_state_exposure,
    loss_targets,
    resolve_on_loss,
)
from .phases import hold_point, land_phase, landing_spot, route_phase
from .report import MissionReport
from .route import RoutePlan, leg_tolerance, prepare_route, visits, yaw_offset
from .segments import join_segments
from .strikes import first_strike, moving_clearance, struck_mover

# Random stream of the planner seeds of the legs after the first [-].
LOSS_LEG_STREAM = 31


@dc.dataclass
class MissionResult:
    success: bool
    outcome: str  # reached_goal, landed, crashed, no_path
    failure_time: float
    lost: tuple
    replan_time_s: float
    min_clearance_m: float
    segments: List[tuple]  # (label, t (N,), x (17, N))
    info: MissionReport  # the report (mission/report.py FIELDS)

    def flight(self, dt=0.05) -> np.ndarray:
        """(t, x, y, z) rows every ``dt`` s over all segments."""
        t, x = join_segments(self.segments)
        return resample(t, x[0:3], dt)

def run_mission(config: Config, world: World, failures: Sequence[RotorFailure], seed=None,
                progress=None, route: RoutePlan | None = None,
                on_loss: str | None = None) -> MissionResult:
    """The whole mission (see the module docstring).  ``route``: a
    :func:`prepare_route` result for this world and seed, to reuse;
    ``seed`` defaults to ``planner.rrt.seed``; ``on_loss``: where the
    damaged vehicle goes (:func:`resolve_on_loss`; three lost rotors always
    land)."""
    seed = config.planner.rrt.seed if seed is None else int(seed)
    radius = config.vehicle.radius
    world.require_valid(radius)
    on_loss = resolve_on_loss(world, on_loss)
    if not failures:
        raise ValueError("a mission needs at least one failure (--failed)")
    lost = set()
    for f in failures:
        lost |= set(f.rotors)
    lost = FailureCase.of(sorted(lost))  # all four lost is an error
    check_no_adjacent_stage(failures, "a mission")
    planner = config.planner
    controller = config.controller
    route_plan = route if route is not None else prepare_route(config, world, seed)
    info = MissionReport(route_plan.info)
    route, healthy_tree = route_plan.route, route_plan.tree
    if healthy_tree is not None:  # the repair prunes a copy; the plan stays reusable
        healthy_tree = dc.replace(healthy_tree, valid=list(healthy_tree.valid))

    # Phase A: the route, the failures, the switch and the spin-up.
    t_fail = min(f.time for f in failures)
    t_last = max(f.time for f in failures)
    info["failure_in_exposure"] = in_intervals(t_fail, info["exposed_intervals_s"], 0.1)
    tr = controller.transition
    t_end = (t_last + controller.detection_delay + tr.hold_time + tr.ramp_time
             + planner.settle_after_transition)
    replans = []  # [{time, reason}]
    watch = Guard(config, world, seed, replans, info, healthy_tree,
                  route_margin=route_plan.info.get("route_margin_m"),
                  hover_excursion=(route_plan.info.get("swing_library")
                                   or {}).get("hover_excursion_m")) \
        if world.moving_obstacles else None
    if watch is None:
        t_route, x_route, end, flags, t_now, rec = route_phase(config, world, route, failures,
                                                      planner.min_delta, t_end, yaw_offset(config))
        info["transition_hold"] = rec
        info["detection"] = flags.pop("detection", None)
        segments = [("route (four rotors) and failure", t_route, x_route)]
    else:
        segments = []
        x0 = np.array(dynamics.hover_state(config.vehicle,
                                           (route[0][0], route[0][1], world.altitude)))
        # Leg by leg (one leg without inspection points): an obstacle replan
        # goes to the leg's end, so no inspection point is skipped.
        end, t_now, why = NodeState(x0, x0[0:6].copy()), 0.0, None
        flown_free = np.column_stack([route_plan.t, route_plan.x[0:3].T])
        first = 0
        for j, last_i in enumerate(route_plan.leg_ends):
            final = j == len(route_plan.leg_ends) - 1
            t_leg = 0.0 if j == 0 else (route_plan.leg_times[j - 1] or 0.0)
            watch.goal = route[last_i]
            end, t_now, why = fly_guarded(watch, (), end, t_now, route[first:last_i + 1],
                                          flown_free[flown_free[:, 0] >= t_leg], planner.min_delta,
                                          t_end, segments, "route (four rotors) and failure",
                                          failures=failures, t_fail=t_fail,
                                          yaw=yaw_offset(config), stop_at_goal=not final,
                                          progress=progress)
            # On to the next leg only while the failure has not come (a leg
            # ended by arriving after it leaves the rest to phase B).
            if why != "arrived" or final or t_now >= t_fail:
                break
            first = last_i
        t_route, x_route = join_segments(segments)
        flags = {"crashed": why == "ground contact", "done": why == "arrived"}
    tol = leg_tolerance(config)
    points = np.asarray(world.inspection, float).reshape(-1, 2)
    seen = visits(points, t_route, x_route, tol)
    seen = [v if v is not None and v <= t_fail else None for v in seen]
    info["on_loss"] = "land" if lost.kind == "three" else on_loss
    info["inspection_visits"] = [{"point": i, "time_s": v} for i, v in enumerate(seen)]
    i0 = int(np.searchsorted(t_route, t_fail))
    if i0 < len(t_route):
        w = (t_route >= t_fail) & (t_route <= t_fail + 3.0)
        info["transition_excursion_m"] = float(np.max(np.hypot(
            x_route[0, w] - x_route[0, i0], x_route[1, w] - x_route[1, i0]))) if np.any(w) else 0.0
        # The prediction against what happened: the worst clearance predicted
        # for a loss within 0.1 s of this one, and the clearance flown in the
        # 3 s after it (a finite number only when there are obstacles).
        pts = densify(x_route[0:3, w].T, planner.check_interval) if np.any(w) else np.zeros((0, 3))
        flown = float(np.min(world.clearance(pts, radius))) if len(pts) else None
        predicted = route_plan.predicted
        near = np.abs(predicted[:, 0] - t_fail) <= 0.1 + 1e-9 if len(predicted) else []
        pred = float(np.min(route_plan.predicted[near, 1])) if np.any(near) else None
        info["transition_min_clearance_m"] = flown
        info["predicted_clearance_m"] = pred if pred is None or np.isfinite(pred) else None
    info.update(loss_state_exposure(config, world, t_route, x_route, t_fail))
    replan_time = 0.0

    def goal_error(node, target=None) -> float:
        """Distance of the vehicle from ``target`` (default the goal) [m]."""
        target = world.goal if target is None else target
        return float(np.linalg.norm(node.x[0:3] - np.array([*target, world.altitude])))

    def finish(outcome, **extra):
        allx = np.concatenate([s[2] for s in segments], axis=1)
        pts = densify(allx[0:3].T, planner.check_interval)
        clear = float(np.min(world.pillar_clearance(pts, radius)))
        t_hit, what = first_strike(world, segments, radius, planner.check_interval)
        if outcome == "crashed" and t_hit is None and flags.get("ground"):
            t_hit, what = flags["ground"], "ground"
        hit = t_hit is not None
        if hit:  # a strike is a crash, whatever the mission went on to do
            outcome = "crashed"
        info.update(extra)
        info["min_clearance_moving_m"] = None
        ts, xs = join_segments(segments)  # the whole flight, in time order
        if world.moving_obstacles:
            _, cm = moving_clearance(world, ts, xs[0:3].T, radius)
            info["min_clearance_moving_m"] = float(np.min(cm))
        info["replans"] = replans
        if watch is not None:
            info["flown_candidates"] = watch.flown_count
            info["flown_budget_used"] = watch.flown_count >= planner.flown_budget
            info["flown_budget_spent_s"] = watch.budget_spent_s
            info["evasions"] = watch.evasions
            info["blocked_time_s"] = round(watch.blocked_s, 3)
        if len(world.inspection):
            done = visits(np.asarray(world.inspection, float), ts, xs, leg_tolerance(config))
            info["inspection_visits"] = [{"point": i, "time_s": v} for i, v in enumerate(done)]
        info["collision"] = hit
        info["strike_time_s"] = t_hit
        info["strike_with"] = what
        info["strike_mover"] = (struck_mover(world, segments, t_hit, radius)
                                if what == "moving_obstacle" else None)
        success = outcome in ("reached_goal", "landed")
        return MissionResult(success, outcome, t_fail, lost.failed, replan_time,
                             clear if np.isfinite(clear) else None, segments, info)

    def land_at(node, t_cur, spot, label):
        """Descend at ``spot`` from ``node`` at ``t_cur`` [s] to touchdown,
        and finish: ``landed``, or ``crashed`` without a touchdown in time
        or faster than ``planner.safe_touchdown_speed``."""
        t_land, x_land, v = land_phase(config, world, lost.failed, node, t_cur, spot)
        segments.append((label, t_land, x_land))
        if v is None:
            return finish("crashed", note="no touchdown within the time limit")
        speed = float(np.linalg.norm(v))
        info["touchdown_speed_m_s"] = speed
        info["touchdown_vertical_speed_m_s"] = float(-v[2])
        info["landing_spot"] = x_land[0:2, -1].tolist()
        if speed > planner.safe_touchdown_speed:
            flags["ground"] = float(t_land[-1])
            return finish("crashed", note="touchdown faster than planner.safe_touchdown_speed")
        return finish("landed")

    if flags["crashed"]:
        flags["ground"] = float(t_route[-1])
        return finish("crashed")
    if t_now < t_fail:
        return finish("reached_goal", note="route finished before the failure time")

    if lost.kind == "three":
        spot, spot_clear = landing_spot(world, end.x[0:2], radius, planner.land_clearance,
                                        planner.land_search_radius)
        info["landing_target"] = spot.tolist()
        info["landing_target_clearance_m"] = spot_clear
        return land_at(end, t_now, spot, "hover and land (three rotors lost)")

    legs = []  # after the loss: one record per target planned for
    info["loss_legs"] = legs

    def damaged_leg(j, node, t_cur, target, center):
        """RRT_FLY for the damaged case from the full state ``node`` at
        ``t_cur`` [s] to ``target`` [x, y] (the first leg repairs the healthy
        tree), then the plan flown (guarded among movers).  ``center``: the
        set-point the vehicle holds about.  Returns (status: "arrived",
        "crashed", "no_path" or "no_path:<note>", end NodeState, time [s],
        the set-point it ends about)."""
        nonlocal replan_time
        t0 = time.perf_counter()
        guides, preds, tree = np.zeros((0, 2)), None, healthy_tree if j == 0 else None
        if watch is not None:  # the movers known now, and the latest tree
            preds = watch.sense(node.x[0:2], t_cur)
            if j == 0:
                tree = None if watch.tree is None else \
                    dc.replace(watch.tree, valid=list(watch.tree.valid))
        if tree is not None:
            guides, pruned = prune_tree(tree, world, radius, steer.delta + planner.clearance_margin,
                                        planner.check_interval, sweeps=preds or ())
            if j == 0:
                info["tree_repair"] = {"healthy_nodes": tree.n, "pruned": pruned,
                                       "reused_as_guides": len(guides)}
        # The vehicle has settled where it held: if its state is the case's
        # converged hover (up to yaw), reused flights apply from the root.
        root = steer.as_library_node(node, center)
        if j == 0:
            info["root_matches_converged_hover"] = steer.last_match
        leg_seed = seed if j == 0 else \
            int(np.random.default_rng([seed, LOSS_LEG_STREAM, j]).integers(0, 2 ** 31))
        timed = {} if watch is None else {"predictions": preds, "start_time": t_cur,
                                          "waits": planner.replan_waits}
        try:
            case_plan = plan_case(config, world, lost.failed, start=node.x[0:2].copy(),
                           goal=np.asarray(target, float), seed=leg_seed, root=root,
                           progress=progress, guides=guides, **timed)
        except ValueError as e:
            legs.append({"target": [float(v) for v in target], "success": False,
                         "message": str(e)})
            return "no_path:" + str(e), node, t_cur, center
        if watch is not None:
            watch.tree = case_plan.result.tree
        replan_time += time.perf_counter() - t0
        legs.append({"target": [float(v) for v in target], "success": case_plan.result.success,
                     "nodes": case_plan.result.tree.n, "message": case_plan.result.message})
        if j == 0:
            info.update({"replan_nodes": case_plan.result.tree.n,
                         "replan_message": case_plan.result.message,
                         "delta_m": case_plan.steer.delta,
                         "replan_path": case_plan.result.waypoints.tolist()})
        if not case_plan.result.success:
            if watch is None:
                return "no_path", node, t_cur, center
            # Among movers the hold is not safe by itself: keep guarding it
            # (evading, and replanning as the movers move) until the time limit.
            e_end, t_e, why = fly_guarded(watch, lost.failed, node, t_cur, center[None, :],
                                          np.zeros((0, 4)), case_plan.steer.delta, t_cur, segments,
                                          "hold (no path)", progress=progress, hold=True)
            if why == "ground contact":
                flags["ground"] = float(t_e)
                return "crashed", e_end, t_e, center
            if why == "arrived":  # an obstacle replan from the hold reached the target
                return "arrived", e_end, t_e, np.asarray(target, float)
            return "no_path", e_end, t_e, center
        fl = case_plan.result.flight()
        if len(fl) < 2:  # the vehicle already holds within the target's tolerance
            legs[-1]["note"] = "held there: the target within the tolerance"
            return "arrived", node, t_cur, center
        wps = waypoint_targets(case_plan)
        until = t_cur + LOSS_TIME_FACTOR * (fl[-1, 0] - fl[0, 0]) + LOSS_TIME_SLACK_S
        if watch is not None:
            n0 = len(segments)
            e_end, t_e, why = fly_guarded(
                watch, lost.failed, node, t_cur, wps,
                np.column_stack([fl[:, 0] - fl[0, 0] + t_cur, fl[:, 1:4]]), case_plan.steer.delta,
                until, segments, "replanned path (rotors lost)", progress=progress,
                release=waypoint_releases(case_plan), waits=plan_waits(case_plan))
            info["segments_after_loss"] = info.get("segments_after_loss", 0) + len(segments) - n0
            if why == "ground contact":
                flags["ground"] = float(t_e)
                return "crashed", e_end, t_e, center
            if why == "blocked":
                return ("no_path:held for movers until the time limit "
                        "(planner.max_blocked_time used up)"), e_end, t_e, center
            if why != "arrived":  # nothing struck: the time limit came first
                return ("no_path:the time limit came before the target (flying its plan)",
                        e_end, t_e, center)
            return "arrived", e_end, t_e, wps[-1]
        ex = execute(flown_config(config), world, lost.failed, node, wps, case_plan.steer.delta,
                     duration=until - t_cur, t0=t_cur)
        segments.append(("replanned path (rotors lost)", ex.t, ex.x))
        if ex.crashed:
            flags["ground"] = float(ex.t[-1])
            return "crashed", ex.end, float(ex.t[-1]), center
        if not ex.reached_goal:  # nothing struck: the time limit came first
            return ("no_path:the time limit came before the target (flying its plan)", ex.end,
                    float(ex.t[-1]), center)
        return "arrived", ex.end, float(ex.t[-1]), wps[-1]

    # Phase B: replan from the current (spinning) state, repairing the tree,
    # to each target of the on-loss choice in turn.
    targets = loss_targets(on_loss, world, seen)
    if on_loss == "land":
        spot, spot_clear = landing_spot(world, end.x[0:2], radius, planner.land_clearance,
                                        planner.land_search_radius)
        info["landing_target"] = spot.tolist()
        info["landing_target_clearance_m"] = spot_clear
        held = hold_point(t_route, x_route)
        targets = [] if np.hypot(*(spot - held)) <= planner.min_delta else [spot]
    info["loss_targets"] = [[round(float(v), 3) for v in p] for p in targets]
    # The damaged case's FLY calibration (delta, T, reusable flights) is a
    # one-off design step, like its LQR synthesis: done before the clock.
    tc = time.perf_counter()
    steer = steer_for(config, lost.failed, world.altitude)
    info["calibration_time_s"] = time.perf_counter() - tc
    try:
        world.check_point(end.x[0:2].copy(), radius, "replan start")
    except ValueError:
        return finish("crashed", note="the vehicle is inside an obstacle after the failure")
    center = hold_point(t_route, x_route)  # where the vehicle settled (its hover's centre)
    replans.append({"time": round(float(t_now), 3), "reason": "rotor_loss"})
    node, t_cur = end, t_now
    for j, target in enumerate(targets):
        if watch is not None:
            watch.goal = np.asarray(target, float)
        status, node, t_cur, center = damaged_leg(j, node, t_cur, target, center)
        if status == "crashed":
            return finish("crashed")
        if status.startswith("no_path"):
            return finish("no_path", goal_error_m=goal_error(node, target),
                          **({"note": status[8:]} if status.startswith("no_path:") else {}))
    if on_loss == "land":  # the spot chosen above (not read back from the report)
        return land_at(node, t_cur, spot, "land (rotors lost)")
    return finish("reached_goal", goal_error_m=goal_error(node, targets[-1]))
