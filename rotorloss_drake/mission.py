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
    """(time [s], what) of the hull's first contact with a pillar, wall or
    moving obstacle (where it really is at that time) along the flown
    segments, or (None, None).  Ground contact is judged by the
    landing/crash logic, not here."""
    t = np.concatenate([s[1] for s in segments])
    x = np.concatenate([s[2] for s in segments], axis=1)
    order = np.argsort(t, kind="stable")
    t, p = t[order], x[0:3, order].T
    air = p[:, 2] > radius
    walls = world.clearance(p, radius)
    pill = world.pillar_clearance(p, radius)
    bad = np.flatnonzero(air & (walls < 0))
    hit = (float(t[bad[0]]), "pillar" if pill[bad[0]] < 0 else "wall") if len(bad) else None
    if world.moving_obstacles:
        tm, c = _moving_clearance(world, t, p, radius)
        ok = tm >= 0  # the dense samples' rows
        pz = np.interp(tm, t, p[:, 2])
        mb = np.flatnonzero((c < 0) & (pz > radius) & ok)
        if len(mb) and (hit is None or tm[mb[0]] < hit[0]):
            hit = (float(tm[mb[0]]), "moving_obstacle")
    return hit if hit is not None else (None, None)


def _moving_clearance(world, t, p, radius, dt: float = 0.01):
    """Times (M,) [s] every ``dt`` over the flight (t (N,), p (N, 3)) and the
    hull's clearance to the movers where they really are then [m] (M,)."""
    from .planning.movers import true_clearance
    t, i = np.unique(t, return_index=True)
    p = p[i]
    tm = np.union1d(np.arange(t[0], t[-1], dt), t)
    xy = np.column_stack([np.interp(tm, t, p[:, 0]), np.interp(tm, t, p[:, 1])])
    return tm, true_clearance(world.movers, tm, xy, radius)


class _Watch:
    """Sensing and obstacle replanning along the mission (worlds with
    moving obstacles): the flight is simulated in chunks of
    ``planner.sense_interval`` s; between chunks the movers within
    ``world.sensing_range`` are sensed (position and velocity, predicted at
    constant velocity) and the remaining plan is checked against them in space
    and time, for the whole mission.  A blocked vehicle holds, or evades to a
    point the predictions leave clear, resumes its plan once it is clear, and
    otherwise replans (see :meth:`fly`; docs/planning.md, "Moving obstacles")."""

    def __init__(self, config, world, seed, replans, info, tree):
        self.config, self.world, self.seed = config, world, seed
        self.pp = config.planner
        self.radius = config.vehicle.radius
        self.replans, self.info = replans, info
        self.tree = tree  # the latest RRT_FLY tree (a copy the repair may prune)
        self.n_obstacle = 0
        self.evasions = 0
        self.blocked_s = 0.0  # time held for movers, counted against max_blocked_time [s]
        self.known = set()
        info["sensed"] = []  # [{time, mover}] each time a mover comes into range
        info["obstacle_replans"] = []
        info["obstacle_resumes"] = []  # times a held vehicle went on with its plan [s]
        info["transition_evasions"] = []  # [{time, to}] hold-point moves in the transition

    def sense(self, xy, t):
        from .planning.movers import sense
        preds = sense(self.world.movers, xy, t, self.world.sensing_range, self.pp.mover_horizon)
        now = {p.index for p in preds}
        for i in sorted(now - self.known):
            self.info["sensed"].append({"time": round(float(t), 3), "mover": int(i)})
        self.known = now
        return preds

    def remaining(self, plan, xy, k_prev):
        """Index of the plan sample nearest to ``xy`` at or after ``k_prev``
        (within its next 30 s)."""
        if len(plan) == 0:
            return 0
        w = np.flatnonzero(plan[k_prev:, 0] <= plan[k_prev, 0] + 30.0) + k_prev
        d = np.hypot(plan[w, 1] - xy[0], plan[w, 2] - xy[1])
        return int(w[int(np.argmin(d))])

    def route_blocked(self, preds, plan, k, t, delta, strict=False) -> bool:
        """Is the plan from sample k on (its times moved so that sample k is
        now, ``t``), blocked by the predictions in space and time?  With half
        the planning margin and time tolerance, or (``strict``: to resume a
        plan after a hold) all of them - hysteresis against flip-flopping."""
        f = 1.0 if strict else 0.5
        from .planning.movers import predicted_clearance
        if not preds or len(plan) == 0:
            return False
        rest = plan[k:]
        eta = t + rest[:, 0] - rest[0, 0]
        near = eta <= t + self.pp.mover_horizon
        if not np.any(near):
            return False
        c = predicted_clearance(preds, eta[near], rest[near, 1:3],
                                self.radius + delta + f * self.pp.mover_margin,
                                f * self.pp.mover_time_tolerance)
        return bool(np.min(c) < 0)

    def _look(self):
        return self.pp.mover_hold_time + self.pp.mover_time_tolerance

    def threat(self, preds, xy, target, t, delta, look=None) -> float:
        """Least predicted clearance [m] of moving from ``xy`` to ``target``
        at evade_speed and holding there over the hold time (or ``look`` s;
        < 0: threatened)."""
        from .planning.movers import approach_clearance
        pp = self.pp
        return float(approach_clearance(preds, xy, [target], t, pp.evade_speed,
                                        self._look() if look is None else look,
                                        self.radius + delta + pp.mover_margin,
                                        pp.mover_time_tolerance)[0])

    def static_free(self, need):
        """Does the straight move a -> b keep ``need`` [m] beyond the hull
        from the pillars and walls?"""

        def free(a, b):
            z = self.world.altitude
            pts = densify(np.array([[a[0], a[1], z], [b[0], b[1], z]]), self.pp.check_interval)
            return bool(np.min(self.world.clearance(pts, self.radius)) >= need)
        return free

    def evasion(self, preds, xy, t, delta, room=None):
        """(target (2,), score [m]) of :func:`movers.evasion_target`, the
        straight move keeping ``room`` [m] (default delta + clearance_margin)
        beyond the hull from the pillars and walls; with a larger ``room``
        that leaves nothing clear of the movers, the default one."""
        from .planning.movers import evasion_target
        pp = self.pp
        best = None
        for need in ([room] if room is not None else []) + [delta + pp.clearance_margin]:
            tg, sc = evasion_target(preds, xy, t, pp.evade_speed, self._look(),
                                    self.radius + delta + pp.mover_margin,
                                    pp.mover_time_tolerance, pp.evade_distance,
                                    self.static_free(need), prefer=pp.mover_margin)
            if sc >= 0:
                return tg, sc
            if best is None or sc > best[1]:
                best = (tg, sc)
        return best

    def re_evade(self, preds, xy, t, delta, current, sc, room=None):
        """A new evasion point for a vehicle whose hold point ``current`` is
        threatened (its :meth:`threat` score ``sc`` < 0), or None if nothing
        is clearly better (hysteresis of 0.05 m in place and in score)."""
        new, sc_new = self.evasion(preds, xy, t, delta, room=room)
        if np.hypot(*(new - current)) > 0.05 and (sc_new >= 0 or sc_new > sc + 0.05):
            return new
        return None

    def resume_blocked(self, preds, xy, plan, k, t, delta) -> bool:
        """Would flying back from ``xy`` to plan sample k (straight, at
        evade_speed) and then the rest of the plan meet the predictions
        or, on the way back, a pillar or wall?"""
        from .planning.movers import approach_clearance
        pp = self.pp
        p0 = plan[k, 1:3]
        back = float(np.hypot(*(p0 - xy)))
        if back > 1e-3:
            if not self.static_free(delta + pp.clearance_margin)(xy, p0):
                return True
            c = approach_clearance(preds, xy, [p0], t, pp.evade_speed, 0.0,
                                   self.radius + delta + pp.mover_margin,
                                   pp.mover_time_tolerance, n=max(2, int(np.ceil(back / 0.1)) + 1))
            if c[0] < 0:
                return True
        return self.route_blocked(preds, plan, k, t + back / pp.evade_speed, delta, strict=True)

    def replan(self, failed, node, hold_xy, t, preds, progress=None):
        """RRT_FLY (time-aware) from the full state ``node`` at time ``t``,
        repairing the latest tree by the predicted sweeps.  Returns the
        CasePlan or None."""
        from .planning.planner import plan_case, prune_tree, steer_for
        pp = self.pp
        steer = steer_for(self.config, failed, self.world.altitude)
        guides = np.zeros((0, 2))
        pruned = 0
        if self.tree is not None:
            tr = dc.replace(self.tree, valid=list(self.tree.valid))
            guides, pruned = prune_tree(tr, self.world, self.radius, pp.clearance_margin,
                                        pp.check_interval, sweeps=preds)
        root = steer.as_library_node(node, hold_xy)
        k = self.n_obstacle
        self.n_obstacle += 1
        seed = int(np.random.default_rng([self.seed, 13, k]).integers(0, 2 ** 31))
        self.replans.append({"time": round(float(t), 3), "reason": "obstacle"})
        t0 = time.perf_counter()
        cfg = dc.replace(self.config, planner=dc.replace(pp, rrt=dc.replace(
            pp.rrt, max_time=min(pp.rrt.max_time, pp.mover_plan_time))))
        # Four rotors: the route's failure-aware margin (room for the swing of
        # a loss along the new path) only; if it finds nothing the vehicle
        # holds and retries.  The plain margin would let a loss on the new
        # path swing into a pillar.
        margins = [None]
        if not failed and (self.info.get("route_margin_m") or 0) > pp.clearance_margin:
            margins = [self.info["route_margin_m"]]
        try:
            for m in margins:
                rp = plan_case(cfg, self.world, failed, start=node.x[0:2].copy(), seed=seed,
                               root=root, guides=guides, predictions=preds,
                               start_time=float(t), progress=progress, margin=m)
                if rp.result.success:
                    break
        except ValueError as e:  # e.g. the vehicle is inside a pillar's clearance
            self.info["obstacle_replans"].append({"time": float(t), "success": False,
                                                  "message": str(e)})
            return None
        self.info["obstacle_replans"].append({
            "time": round(float(t), 3), "success": rp.result.success,
            "nodes": rp.result.tree.n, "pruned": pruned, "guides": len(guides),
            "root_matches_converged_hover": steer.last_match["matched"],
            "movers": [p.index for p in preds], "planning_time_s": time.perf_counter() - t0,
            "path": rp.result.waypoints.tolist() if rp.result.success else []})
        if not rp.result.success:
            return None
        self.tree = rp.result.tree
        return rp

    def fly(self, failed, node, t0, waypoints, plan, delta, until, segments, label,
            failures=(), t_fail=np.inf, yaw=None, stop_at_goal=True, progress=None,
            hold=False):
        """Fly ``waypoints`` from ``node`` at ``t0`` to ``until`` [s] (or the goal,
        or the ground), sensing between chunks.  Appends the flown pieces to
        ``segments``.  Returns (end NodeState, time [s], reason: "arrived",
        "ground contact", "time", or "blocked": held for movers at the time
        limit).

        The plan (rows t, x, y, z with times from t0) is checked against the
        predictions at every chunk, for as long as the mission lasts (also
        after the last obstacle replan).  When it is blocked the vehicle
        holds, or evades to a point the predictions leave clear; it resumes
        the plan as soon as the plan is clear again, and otherwise replans
        from its full state (up to ``planner.max_obstacle_replans``).  The
        time spent held lengthens ``until`` (at most by
        ``planner.max_blocked_time`` in all).  ``hold``: start held at the
        first waypoint (after a failed replan; the plan may be empty)."""
        from .planning.execute import ChunkedFlight
        from .planning.planner import steer_for, waypoint_targets
        pp = self.pp
        plan = np.asarray(plan, float).reshape(-1, 4)
        wps = np.asarray(waypoints, float).reshape(-1, 2)

        fl = None

        def leg(wp, hold, start, tt):
            # Each new flight goes on from the last one's heading: a hold
            # keeps the track's heading (the transition swing's axis).
            return ChunkedFlight(self.config, self.world, failed, start, wp, delta,
                                 failures=failures, t0=tt, hold_on_failure=bool(failures),
                                 stop_at_goal=stop_at_goal and not hold,
                                 track_yaw_offset=yaw,
                                 previous_heading=None if fl is None else fl.heading())
        fl = leg(wps[:1] if hold else wps, hold, node, t0)
        k, t, mode, target, t_hold, t_retry, t_block = 0, t0, "plan", None, 0.0, -np.inf, t0
        if hold:
            mode, target, t_retry = "hold", wps[0].copy(), t0 + pp.mover_hold_time
        extend = not failures  # phase A ends with the failure transition, not later
        # Four rotors: an evasion point keeps room for the swing of a loss
        # there (the swing library's hover excursion), where one is clear.
        room = None
        if not failed:
            sl = self.info.get("swing_library") or {}
            if sl.get("hover_excursion_m"):
                room = float(sl["hover_excursion_m"]) + pp.clearance_margin

        def lengthen(until_, t_now):
            """``until_`` lengthened by the time held since t_block, within the budget."""
            if not extend:
                return until_
            dt = min(t_now - t_block, max(0.0, pp.max_blocked_time - self.blocked_s))
            self.blocked_s += dt
            return until_ + dt

        while True:
            # While held the limit is the nominal one plus what is left of the budget.
            lim = until if mode == "plan" or not extend else \
                until + max(0.0, pp.max_blocked_time - self.blocked_s)
            reason = fl.advance_to(min(t + pp.sense_interval, lim))
            t = fl.time
            if reason is not None or t >= lim - 1e-9:
                segments.append((label if mode == "plan" else "hold (mover)", *fl.trajectory()))
                if mode == "hold":  # the last hold counts too (reporting)
                    lengthen(until, t)
                if reason is None and mode == "hold" and t >= t_fail:
                    reason = "time"  # phase A: the failure transition ends it
                return fl.node(), t, reason or ("time" if mode == "plan" else "blocked")
            cur = fl.node()
            xy = cur.x[0:2].copy()
            if t >= t_fail:
                # The failure transition owns the vehicle; once it holds, the
                # hold point may still move away from a predicted mover (the
                # transition's room from pillars and walls where possible).
                if fl.held():
                    preds, hp = self.sense(xy, t), fl.hold_point()
                    sc = self.threat(preds, xy, hp, t, delta)
                    new = None if sc >= 0 else \
                        self.re_evade(preds, xy, t, delta, hp, sc, room=pp.hold_clearance)
                    if new is not None:
                        fl.move_hold(new)
                        self.evasions += 1
                        self.info["transition_evasions"].append(
                            {"time": round(float(t), 3),
                             "to": [round(float(v), 3) for v in new]})
                continue
            preds = self.sense(xy, t)
            if mode == "plan":
                k = self.remaining(plan, xy, k)
                # Blocked: the plan as timed, or - whatever the plan's timing,
                # which the stop-and-go flight may lag - the vehicle where it
                # is now over the next sense_interval + mover_time_tolerance.
                if not self.route_blocked(preds, plan, k, t, delta) and \
                        self.threat(preds, xy, xy, t, delta, look=pp.sense_interval) >= 0:
                    continue
                # Blocked: hold where the vehicle is, or evade.
                wps = wps[min(fl.view.waypoint_index(), len(wps) - 1):]
                segments.append((label, *fl.trajectory()))
                target, mode, t_hold, t_block = xy, "hold", t, t
                if self.threat(preds, xy, target, t, delta) < 0:
                    target, _ = self.evasion(preds, xy, t, delta, room=room)
                    self.evasions += 1
                fl = leg(target[None, :], True, cur, t)
                continue
            # Holding (or evading).  Threatened where it goes: evade again.
            sc = self.threat(preds, xy, target, t, delta)
            if sc < 0:
                new = self.re_evade(preds, xy, t, delta, target, sc, room=room)
                if new is not None:
                    segments.append(("hold (mover)", *fl.trajectory()))
                    target, t_hold = new, t
                    self.evasions += 1
                    fl = leg(target[None, :], True, cur, t)
                continue
            # The plan clear again: resume it (back to where it was left).
            if len(plan) and not self.resume_blocked(preds, xy, plan, k, t, delta):
                segments.append(("hold (mover)", *fl.trajectory()))
                p0 = plan[k, 1:3]
                back = wps if np.hypot(*(p0 - xy)) <= delta else np.vstack([p0[None, :], wps])
                until = lengthen(until, t)
                fl, mode = leg(back, False, cur, t), "plan"
                self.info["obstacle_resumes"].append(round(float(t), 3))
                continue
            if self.n_obstacle >= pp.max_obstacle_replans or t < t_retry:
                continue
            steer = steer_for(self.config, failed, self.world.altitude)
            steer.as_library_node(cur, target)
            if not (steer.last_match["matched"] or t - t_hold >= pp.mover_hold_time):
                continue
            rp = self.replan(failed, cur, target, t, preds, progress)
            if rp is None:
                t_retry = t + pp.mover_hold_time  # hold on; retry later
                continue
            segments.append(("hold (mover)", *fl.trajectory()))
            label = "replanned path (mover, rotors lost)" if failed else "replanned path (mover)"
            wps = waypoint_targets(rp)
            if len(wps) == 0:
                wps = np.asarray(rp.goal, float)[None, :]
            f = rp.result.flight()
            plan = np.column_stack([f[:, 0] - f[0, 0] + t, f[:, 1:4]]) if len(f) else \
                np.zeros((0, 4))
            k, mode = 0, "plan"
            until = lengthen(until, t)
            if not failures and len(f):  # after the loss: time for the new plan
                until = max(until, t + 2.0 * (f[-1, 0] - f[0, 0]) + 20.0)
            fl = leg(wps, False, cur, t)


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
    replans = []  # [{time, reason}]
    watch = _Watch(config, world, seed, replans, info, healthy_tree) \
        if world.moving_obstacles else None
    if watch is None:
        tA, xA, end, flags, t_now = _route_phase(config, world, route, failures, pp.min_delta,
                                                 t_end, yaw_offset(config))
        segments = [("route (four rotors) and failure", tA, xA)]
    else:
        from . import dynamics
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
        t_hit, what = _first_strike(world, segments, radius, pp.check_interval)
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
            _, cm = _moving_clearance(world, tt[o], allx[0:3, o].T, radius)
            info["min_clearance_moving_m"] = float(np.min(cm))
        info["replans"] = replans
        if watch is not None:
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
    hold_xy = _hold_point(tA, xA)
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
