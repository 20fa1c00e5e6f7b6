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

from .builders import build_closed_loop
from .config import Config
from .envelope import in_intervals
from .failure import RotorFailure
from .failure_cases import FailureCase
from .planning.execute import execute
from .planning.planner import plan_case, prune_tree, waypoint_targets
from .planning.symmetry import NodeState
from .planning.world import World, densify
from .route import RoutePlan, prepare_route, yaw_offset
from .run import advance, ground_contact, resample, start_simulator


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


def _route_phase(config, world, route_xy, failures, radius_wp, duration, yaw_offset):
    """The healthy route with the failures: one closed-loop flight that holds
    where the vehicle is once a failure is detected (then runs to ``duration``)."""
    from . import dynamics
    x0 = np.array(dynamics.hover_state(config.vehicle,
                                       (route_xy[0][0], route_xy[0][1], world.altitude)))
    ex = execute(config, world, (), NodeState(x0, x0[0:6].copy()), route_xy, radius_wp,
                 duration, failures=failures, hold_on_failure=True, stop_at_goal=not failures,
                 track_yaw_offset=yaw_offset)
    flags = {"crashed": ex.crashed, "done": ex.reached_goal}
    return ex.t, ex.x, ex.end, flags, float(ex.t[-1])


def landing_spot(world: World, xy, radius: float, clearance: float, search: float):
    """The nearest point within ``search`` m of ``xy`` whose hull keeps
    ``clearance`` [m] from every pillar and wall (0.1 m grid), or failing
    that the point of largest clearance."""
    g = np.arange(-search, search + 1e-9, 0.1)
    gx, gy = np.meshgrid(g, g)
    keep = gx ** 2 + gy ** 2 <= search ** 2 + 1e-9
    c = np.column_stack([xy[0] + gx[keep], xy[1] + gy[keep], np.full(keep.sum(), world.altitude)])
    clear = world.clearance(c, radius)
    dist = np.hypot(gx[keep], gy[keep])
    ok = clear >= clearance
    k = int(np.argmin(np.where(ok, dist, np.inf))) if np.any(ok) else int(np.argmax(clear))
    return c[k, 0:2].copy(), float(clear[k])


def _land_phase(config, world, lost, start: NodeState, t0, spot):
    d, h = build_closed_loop(config, initial_failed=lost, log="state",
                             goal=(spot[0], spot[1], -100.0), name="mission_land")
    # The set-point far below the ground keeps the descent at land_speed down
    # to contact (the altitude loop's speed limit), instead of slowing to 0.
    sim, _ = start_simulator(config, d, h, start.x, start.filt, t0)
    fl = advance(sim, h, t0 + config.planner.max_land_time, [ground_contact()])
    v = fl.x_end[3:6].copy() if fl.reason == "ground contact" else None
    return fl.trajectory.t, fl.trajectory.x, v


def _hold_point(t, x, window: float = 1.0):
    """The hover centre the vehicle settled on: the time-mean position over
    the last ``window`` s (the precession circle averages out) [m]."""
    i = t >= t[-1] - window
    if np.count_nonzero(i) < 2:
        return x[0:2, -1].copy()
    dt = np.diff(t[i])
    return (x[0:2, i][:, :-1] * dt).sum(axis=1) / dt.sum()


def _first_strike(world, segments, radius, interval):
    """(time [s], what) of the hull's first contact with a pillar or wall
    along the flown segments, or (None, None).  Ground contact is judged by
    the landing/crash logic, not here."""
    t = np.concatenate([s[1] for s in segments])
    x = np.concatenate([s[2] for s in segments], axis=1)
    order = np.argsort(t, kind="stable")
    t, p = t[order], x[0:3, order].T
    air = p[:, 2] > radius
    walls = world.clearance(p, radius)
    pill = world.pillar_clearance(p, radius)
    bad = np.flatnonzero(air & (walls < 0))
    if len(bad) == 0:
        return None, None
    k = int(bad[0])
    return float(t[k]), ("pillar" if pill[k] < 0 else "wall")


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
    lost = FailureCase.of(sorted(lost))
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
    tA, xA, end, flags, t_now = _route_phase(config, world, route, failures, pp.min_delta, t_end,
                                             yaw_offset(config))
    segments = [("route (four rotors) and failure", tA, xA)]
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

    def finish(outcome, **extra):
        allx = np.concatenate([s[2] for s in segments], axis=1)
        pts = densify(allx[0:3].T, pp.check_interval)
        clear = float(np.min(world.pillar_clearance(pts, radius)))
        t_hit, what = _first_strike(world, segments, radius, pp.check_interval)
        if outcome == "crashed" and t_hit is None and flags.get("ground"):
            t_hit, what = flags["ground"], "ground"
        hit = t_hit is not None
        if hit and outcome in ("reached_goal", "landed"):
            outcome = "crashed"
        info.update(extra)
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
        tB, xB, v = _land_phase(config, world, lost.failed, end, t_now, spot)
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
    from .planning.planner import steer_for
    tc = time.perf_counter()
    steer = steer_for(config, lost.failed, world.altitude)
    info["calibration_time_s"] = time.perf_counter() - tc
    t0 = time.perf_counter()
    guides = np.zeros((0, 2))
    if healthy_tree is not None:
        guides, pruned = prune_tree(healthy_tree, world, radius,
                                    steer.delta + pp.clearance_margin, pp.check_interval)
        info["tree_repair"] = {"healthy_nodes": healthy_tree.n, "pruned": pruned,
                               "reused_as_guides": len(guides)}
    start_xy = end.x[0:2].copy()
    try:
        world.check_point(start_xy, radius, "replan start")
    except ValueError:
        return finish("crashed", note="the vehicle is inside an obstacle after the failure")
    # The vehicle has settled where it held: if its state is the case's
    # converged hover (up to yaw), reused flights apply from the root.
    hold_xy = _hold_point(tA, xA)
    root = steer.as_library_node(end, hold_xy)
    info["root_matches_converged_hover"] = steer.last_match
    rp = plan_case(config, world, lost.failed, start=start_xy, seed=seed, root=root,
                   progress=progress, guides=guides)
    replan_time = time.perf_counter() - t0
    info.update({"replan_nodes": rp.result.tree.n, "replan_message": rp.result.message,
                 "delta_m": rp.steer.delta, "replan_path": rp.result.waypoints.tolist()})
    if not rp.result.success:
        return finish("no_path")
    fl = rp.result.flight()
    if len(fl) < 2:  # the vehicle already holds within the goal tolerance
        return finish("reached_goal", note="the failure came at the goal: held there",
                      goal_error_m=float(np.hypot(*(end.x[0:2] - np.asarray(world.goal)))))
    ex = execute(config, world, lost.failed, end, waypoint_targets(rp), rp.steer.delta,
                 duration=2.0 * (fl[-1, 0] - fl[0, 0]) + 20.0, t0=t_now)
    segments.append(("replanned path (rotors lost)", ex.t, ex.x))
    if ex.crashed:
        flags["ground"] = float(ex.t[-1])
        return finish("crashed")
    return finish("reached_goal" if ex.reached_goal else "crashed",
                  goal_error_m=ex.goal_error_m)
