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
from ..config import Config
from ..envelope import in_intervals
from ..failure import RotorFailure
from ..failure_cases import FailureCase, check_no_adjacent_stage
from ..planning.execute import execute
from ..planning.planner import plan_case, prune_tree, steer_for, waypoint_targets
from ..planning.symmetry import NodeState
from ..planning.world import World, densify
from ..run import resample
from .guard import Guard
from .phases import hold_point, land_phase, landing_spot, route_phase
from .route import RoutePlan, prepare_route, yaw_offset
from .strikes import first_strike, moving_clearance


@dc.dataclass
class MissionResult:
    success: bool
    outcome: str  # reached_goal, landed, crashed, no_path
    failure_time: float
    lost: tuple
    replan_time_s: float
    min_clearance_m: float
    segments: List[tuple]  # (label, t (N,), x (17, N))
    info: dict

    def flight(self, dt=0.05) -> np.ndarray:
        """(t, x, y, z) rows every ``dt`` s over all segments."""
        t = np.concatenate([s[1] for s in self.segments])
        x = np.concatenate([s[2] for s in self.segments], axis=1)
        order = np.argsort(t, kind="stable")
        return resample(t[order], x[0:3, order], dt)

def run_mission(config: Config, world: World, failures: Sequence[RotorFailure], seed=None,
                progress=None, route: RoutePlan | None = None) -> MissionResult:
    """The whole mission (see the module docstring).  ``route``: a
    :func:`prepare_route` result for this world and seed, to reuse;
    ``seed`` defaults to ``planner.rrt.seed``."""
    seed = config.planner.rrt.seed if seed is None else int(seed)
    radius = config.vehicle.radius
    world.validate(radius)
    if not failures:
        raise ValueError("a mission needs at least one failure (--failed)")
    lost = set()
    for f in failures:
        lost |= set(f.rotors)
    lost = FailureCase.of(sorted(lost))  # all four lost is an error
    check_no_adjacent_stage(failures, "a mission")
    pp = config.planner
    cp = config.controller
    rp0 = route if route is not None else prepare_route(config, world, seed)
    info = dict(rp0.info)
    route, healthy_tree = rp0.route, rp0.tree
    if healthy_tree is not None:  # the repair prunes a copy; the plan stays reusable
        healthy_tree = dc.replace(healthy_tree, valid=list(healthy_tree.valid))

    # Phase A: the route, the failures, the switch and the spin-up.
    t_fail = min(f.time for f in failures)
    t_last = max(f.time for f in failures)
    info["failure_in_exposure"] = in_intervals(t_fail, info["exposed_intervals_s"], 0.1)
    tr = cp.transition
    t_end = t_last + cp.detection_delay + tr.hold_time + tr.ramp_time + pp.settle_after_transition
    replans = []  # [{time, reason}]
    watch = Guard(config, world, seed, replans, info, healthy_tree) \
        if world.moving_obstacles else None
    if watch is None:
        tA, xA, end, flags, t_now, rec = route_phase(config, world, route, failures,
                                                      pp.min_delta, t_end, yaw_offset(config))
        info["transition_hold"] = rec
        segments = [("route (four rotors) and failure", tA, xA)]
    else:
        segments = []
        x0 = np.array(dynamics.hover_state(config.vehicle,
                                           (route[0][0], route[0][1], world.altitude)))
        end, t_now, why = watch.fly((), NodeState(x0, x0[0:6].copy()), 0.0, route,
                                    np.column_stack([rp0.t, rp0.x[0:3].T]), pp.min_delta, t_end,
                                    segments, "route (four rotors) and failure",
                                    failures=failures, t_fail=t_fail, yaw=yaw_offset(config),
                                    stop_at_goal=False, progress=progress)
        tA = np.concatenate([sg[1] for sg in segments])
        xA = np.concatenate([sg[2] for sg in segments], axis=1)
        o = np.argsort(tA, kind="stable")
        tA, xA = tA[o], xA[:, o]
        flags = {"crashed": why == "ground contact", "done": why == "arrived"}
    i0 = int(np.searchsorted(tA, t_fail))
    if i0 < len(tA):
        w = (tA >= t_fail) & (tA <= t_fail + 3.0)
        info["transition_excursion_m"] = float(np.max(np.hypot(
            xA[0, w] - xA[0, i0], xA[1, w] - xA[1, i0]))) if np.any(w) else 0.0
        # The prediction against what happened: the worst clearance predicted
        # for a loss within 0.1 s of this one, and the clearance flown in the
        # 3 s after it (a finite number only when there are obstacles).
        pts = densify(xA[0:3, w].T, pp.check_interval) if np.any(w) else np.zeros((0, 3))
        flown = float(np.min(world.clearance(pts, radius))) if len(pts) else None
        near = np.abs(rp0.predicted[:, 0] - t_fail) <= 0.1 + 1e-9 if len(rp0.predicted) else []
        pred = float(np.min(rp0.predicted[near, 1])) if np.any(near) else None
        info["transition_min_clearance_m"] = flown
        info["predicted_clearance_m"] = pred if pred is None or np.isfinite(pred) else None
    replan_time = 0.0

    def goal_error(node) -> float:
        """Distance of the vehicle from the goal [m]."""
        return float(np.linalg.norm(node.x[0:3] - np.array([*world.goal, world.altitude])))

    def finish(outcome, **extra):
        allx = np.concatenate([s[2] for s in segments], axis=1)
        pts = densify(allx[0:3].T, pp.check_interval)
        clear = float(np.min(world.pillar_clearance(pts, radius)))
        t_hit, what = first_strike(world, segments, radius, pp.check_interval)
        if outcome == "crashed" and t_hit is None and flags.get("ground"):
            t_hit, what = flags["ground"], "ground"
        hit = t_hit is not None
        if hit:  # a strike is a crash, whatever the mission went on to do
            outcome = "crashed"
        info.update(extra)
        info["min_clearance_moving_m"] = None
        if world.moving_obstacles:
            tt = np.concatenate([s[1] for s in segments])
            o = np.argsort(tt, kind="stable")
            _, cm = moving_clearance(world, tt[o], allx[0:3, o].T, radius)
            info["min_clearance_moving_m"] = float(np.min(cm))
        info["replans"] = replans
        if watch is not None:
            info["flown_candidates"] = watch.flown_count
            info["flown_budget_used"] = watch.flown_count >= pp.flown_budget
            info["evasions"] = watch.evasions
            info["blocked_time_s"] = round(watch.blocked_s, 3)
        info["collision"] = hit
        info["strike_time_s"] = t_hit
        info["strike_with"] = what
        success = outcome in ("reached_goal", "landed")
        return MissionResult(success, outcome, t_fail, lost.failed, replan_time,
                             clear if np.isfinite(clear) else None, segments, info)

    if flags["crashed"]:
        flags["ground"] = float(tA[-1])
        return finish("crashed")
    if t_now < t_fail:
        return finish("reached_goal", note="route finished before the failure time")

    if lost.kind == "three":
        spot, spot_clear = landing_spot(world, end.x[0:2], radius, pp.land_clearance,
                                        pp.land_search_radius)
        info["landing_target"] = spot.tolist()
        info["landing_target_clearance_m"] = spot_clear
        tB, xB, v = land_phase(config, world, lost.failed, end, t_now, spot)
        segments.append(("hover and land (three rotors lost)", tB, xB))
        if v is None:
            return finish("crashed", note="no touchdown within the time limit")
        speed = float(np.linalg.norm(v))
        info["touchdown_speed_m_s"] = speed
        info["touchdown_vertical_speed_m_s"] = float(-v[2])
        info["landing_spot"] = xB[0:2, -1].tolist()
        if speed > pp.safe_touchdown_speed:
            flags["ground"] = float(tB[-1])
            return finish("crashed", note="touchdown faster than planner.safe_touchdown_speed")
        return finish("landed")

    # Phase B: replan from the current (spinning) state, repairing the tree.
    # The damaged case's FLY calibration (delta, T, reusable flights) is a
    # one-off design step, like its LQR synthesis: done before the clock.
    tc = time.perf_counter()
    steer = steer_for(config, lost.failed, world.altitude)
    info["calibration_time_s"] = time.perf_counter() - tc
    t0 = time.perf_counter()
    guides = np.zeros((0, 2))
    preds = None
    if watch is not None:  # the movers known now, and the latest tree
        preds = watch.sense(end.x[0:2], t_now)
        healthy_tree = None if watch.tree is None else \
            dc.replace(watch.tree, valid=list(watch.tree.valid))
    if healthy_tree is not None:
        guides, pruned = prune_tree(healthy_tree, world, radius,
                                    steer.delta + pp.clearance_margin, pp.check_interval,
                                    sweeps=preds or ())
        info["tree_repair"] = {"healthy_nodes": healthy_tree.n, "pruned": pruned,
                               "reused_as_guides": len(guides)}
    start_xy = end.x[0:2].copy()
    try:
        world.check_point(start_xy, radius, "replan start")
    except ValueError:
        return finish("crashed", note="the vehicle is inside an obstacle after the failure")
    # The vehicle has settled where it held: if its state is the case's
    # converged hover (up to yaw), reused flights apply from the root.
    hold_xy = hold_point(tA, xA)
    root = steer.as_library_node(end, hold_xy)
    info["root_matches_converged_hover"] = steer.last_match
    replans.append({"time": round(float(t_now), 3), "reason": "rotor_loss"})
    if watch is None:
        rp = plan_case(config, world, lost.failed, start=start_xy, seed=seed, root=root,
                       progress=progress, guides=guides)
    else:
        rp = plan_case(config, world, lost.failed, start=start_xy, seed=seed, root=root,
                       progress=progress, guides=guides, predictions=preds, start_time=t_now)
        watch.tree = rp.result.tree
    replan_time = time.perf_counter() - t0
    info.update({"replan_nodes": rp.result.tree.n, "replan_message": rp.result.message,
                 "delta_m": rp.steer.delta, "replan_path": rp.result.waypoints.tolist()})
    if not rp.result.success:
        if watch is None:
            return finish("no_path")
        # Among movers the hold is not safe by itself: keep guarding it
        # (evading, and replanning as the movers move) until the time limit.
        e_end, t_e, why = watch.fly(lost.failed, end, t_now, hold_xy[None, :], np.zeros((0, 4)),
                                    rp.steer.delta, t_now, segments, "hold (no path)",
                                    progress=progress, hold=True)
        if why == "ground contact":
            flags["ground"] = float(t_e)
            return finish("crashed")
        if why == "arrived":
            return finish("reached_goal", goal_error_m=goal_error(e_end))
        return finish("no_path")
    fl = rp.result.flight()
    if len(fl) < 2:  # the vehicle already holds within the goal tolerance
        return finish("reached_goal", note="the failure came at the goal: held there",
                      goal_error_m=float(np.hypot(*(end.x[0:2] - np.asarray(world.goal)))))
    if watch is not None:
        n0 = len(segments)
        e_end, t_e, why = watch.fly(
            lost.failed, end, t_now, waypoint_targets(rp),
            np.column_stack([fl[:, 0] - fl[0, 0] + t_now, fl[:, 1:4]]), rp.steer.delta,
            t_now + 2.0 * (fl[-1, 0] - fl[0, 0]) + 20.0, segments,
            "replanned path (rotors lost)", progress=progress)
        if why == "ground contact":
            flags["ground"] = float(t_e)
            return finish("crashed")
        err = goal_error(e_end)
        info["segments_after_loss"] = len(segments) - n0
        if why == "blocked":
            return finish("no_path", goal_error_m=err,
                          note="held for movers until the time limit "
                               "(planner.max_blocked_time used up)")
        if why != "arrived":  # nothing struck: the time limit came first
            return finish("no_path", goal_error_m=err,
                          note="the time limit came before the goal (flying its plan)")
        return finish("reached_goal", goal_error_m=err)
    ex = execute(config, world, lost.failed, end, waypoint_targets(rp), rp.steer.delta,
                 duration=2.0 * (fl[-1, 0] - fl[0, 0]) + 20.0, t0=t_now)
    segments.append(("replanned path (rotors lost)", ex.t, ex.x))
    if ex.crashed:
        flags["ground"] = float(ex.t[-1])
        return finish("crashed")
    if not ex.reached_goal:  # nothing struck: the time limit came first
        return finish("no_path", goal_error_m=ex.goal_error_m,
                      note="the time limit came before the goal (flying its plan)")
    return finish("reached_goal", goal_error_m=ex.goal_error_m)
