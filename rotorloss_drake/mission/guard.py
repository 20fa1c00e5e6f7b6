"""The guard among moving obstacles: sensing along the flight, the plan
checked against the predictions in space and time, hold, evade, resume and
obstacle replans (docs/planning.md, "Moving obstacles")."""

import dataclasses as dc
import time

import numpy as np

from ..planning.world import densify

# The plan sample nearest the vehicle is searched within this much plan time
# from the last one [s].
PLAN_SEARCH_S = 30.0
# A new evasion point must differ by this much in place and in score [m].
REEVADE_HYSTERESIS_M = 0.05
# Blocked again this soon after a resume [s]: the next resume waits a
# mover_time_tolerance (against flip-flopping).
FLIP_FLOP_S = 1.0
# Random streams of the obstacle replans' planner seeds, and of their
# exposure-ranked candidates [-].
REPLAN_STREAM = 13
CANDIDATE_STREAM = 17


def waypoints_left(leg_waypoints, index: int, prefix: int = 0) -> np.ndarray:
    """The plan's waypoints [x, y] [m] still to fly when a plan leg is
    interrupted: the leg's own list (``leg_waypoints`` (N, 2)) from the one
    it is heading for (``index``), less the first ``prefix`` entries that
    are not the plan's (the way back to it after a hold).  Taken from the
    leg itself: an index into another list skips a waypoint (case 35 of the
    mover study cut a corner into a pillar that way)."""
    w = np.asarray(leg_waypoints, float).reshape(-1, 2)
    return w[min(max(int(index), int(prefix)), len(w) - 1):]


class Guard:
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
        self.goal = None  # where obstacle replans go [x, y] [m] (None: the world's goal)
        self.n_obstacle = 0
        self.evasions = 0
        self.blocked_s = 0.0  # time held for movers, counted against max_blocked_time [s]
        self.known = set()
        self.memory = {}  # mover index -> its last in-range Prediction
        info["sensed"] = []  # [{time, mover}] each time a mover comes into range
        info["obstacle_replans"] = []
        info["obstacle_resumes"] = []  # times a held vehicle went on with its plan [s]
        info["transition_evasions"] = []  # [{time, to}] hold-point moves in the transition
        info["flown_choices"] = []  # [{time, kind, index, flown, clear, static_m, moving_m}]
        info["transition_hold"] = None  # the flown choice of the transition's hold point
        self.flown_count = 0  # candidate flights flown ahead [-]

    def sense(self, xy, t):
        """The movers in range at time ``t`` [s] of a vehicle at ``xy`` [m],
        then those remembered from earlier sightings, widened
        (:func:`movers.remembered`)."""
        from ..planning.movers import remembered, sense
        preds = sense(self.world.movers, xy, t, self.world.sensing_range, self.pp.mover_horizon)
        now = {p.index for p in preds}
        for i in sorted(now - self.known):
            self.info["sensed"].append({"time": round(float(t), 3), "mover": int(i)})
        self.known = now
        if not self.pp.remember_movers:
            return preds
        return preds + remembered(self.memory, preds, xy, t, self.world.sensing_range,
                                  self.pp.mover_unseen_growth)

    def remaining(self, plan, xy, k_prev):
        """Index of the plan sample nearest to ``xy`` at or after ``k_prev``
        (within its next 30 s)."""
        if len(plan) == 0:
            return 0
        w = np.flatnonzero(plan[k_prev:, 0] <= plan[k_prev, 0] + PLAN_SEARCH_S) + k_prev
        d = np.hypot(plan[w, 1] - xy[0], plan[w, 2] - xy[1])
        return int(w[int(np.argmin(d))])

    def route_blocked(self, preds, plan, k, t, delta, strict=False) -> bool:
        """Is the plan from sample k on (its times moved so that sample k is
        now, ``t``), blocked by the predictions in space and time?  With half
        the planning margin and time tolerance, or (``strict``: to resume a
        plan after a hold) all of them - hysteresis against flip-flopping."""
        f = 1.0 if strict else 0.5
        from ..planning.movers import predicted_clearance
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
        from ..planning.movers import approach_clearance
        pp = self.pp
        return float(approach_clearance(preds, xy, [target], t, pp.evade_speed,
                                        self._look() if look is None else look,
                                        self.radius + delta + pp.mover_margin,
                                        pp.mover_time_tolerance)[0])

    def static_free(self, need, from_start=False):
        """Does the straight move a -> b keep ``need`` [m] beyond the hull
        from the pillars and walls?  With ``from_start``, a vehicle already
        closer than ``need`` at a may move where it gets no closer (a way
        out from a wall)."""

        def free(a, b):
            z = self.world.altitude
            pts = densify(np.array([[a[0], a[1], z], [b[0], b[1], z]]), self.pp.check_interval)
            c = self.world.clearance(pts, self.radius)
            return bool(np.min(c) >= (min(need, c[0] - 1e-9) if from_start else need))
        return free

    def evasion(self, preds, xy, t, delta, room=None):
        """(target (2,), score [m]) of :func:`movers.evasion_target`, the
        straight move keeping ``room`` [m] (default delta + clearance_margin)
        beyond the hull from the pillars and walls; with a larger ``room``
        that leaves nothing clear of the movers, the default one."""
        from ..planning.movers import evasion_target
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
        if np.hypot(*(new - current)) > REEVADE_HYSTERESIS_M and \
                (sc_new >= 0 or sc_new > sc + REEVADE_HYSTERESIS_M):
            return new
        return None

    def resume_blocked(self, preds, xy, plan, k, t, delta) -> bool:
        """Would flying back from ``xy`` to plan sample k (straight, at
        evade_speed) and then the rest of the plan meet the predictions
        or, on the way back, a pillar or wall?"""
        from ..planning.movers import approach_clearance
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

    def candidates(self, preds, xy, t, delta, room=None):
        """Hold and evasion points for a vehicle at ``xy``, best first by the
        straight-move model (:func:`movers.evasion_candidates`); the flown
        check decides among the first ``planner.flown_candidates``.  With
        ``room`` [m] (four rotors), points whose hull keeps that much from
        the pillars and walls (the swing of a loss during the hold) come
        first within each of the model's groups (clear beyond the mover
        margin, clear, not clear)."""
        from ..planning.movers import evasion_candidates
        pp = self.pp
        cand, score = evasion_candidates(preds, xy, t, pp.evade_speed, self._look(),
                                         self.radius + delta + pp.mover_margin,
                                         pp.mover_time_tolerance, pp.evade_distance,
                                         self.static_free(delta + pp.clearance_margin,
                                                          from_start=True),
                                         prefer=pp.mover_margin)
        if room is not None and len(cand):
            z = np.full((len(cand), 1), self.world.altitude)
            short = self.world.clearance(np.hstack([cand, z]), self.radius) < room
            group = np.where(score >= pp.mover_margin, 0, np.where(score >= 0, 1, 2))
            cand = cand[np.lexsort((np.arange(len(cand)), short, group))]
        return cand

    def check(self, preds, hold_after=0.0):
        """The flown check of a candidate's flight (t, x) against the field
        and ``preds`` (:func:`manoeuvres.check_flight`)."""
        from .manoeuvres import check_flight
        pp = self.pp

        def f(t, x):
            self.flown_count += 1
            return check_flight(self.world, preds, t, x, self.radius, pp.mover_margin,
                                pp.mover_time_tolerance, pp.check_interval,
                                hold_after=hold_after)
        return f

    def record(self, t, kind, choice):
        """Note a flown choice in the report."""
        c = choice.check
        self.info["flown_choices"].append({
            "time": round(float(t), 3), "kind": kind, "index": int(choice.index),
            "flown": int(choice.flown), "clear": bool(choice.clear),
            "static_m": round(float(c.static_m), 4),
            "moving_m": None if not np.isfinite(c.moving_m) else round(float(c.moving_m), 4),
            "to": [round(float(v), 3) for v in c.end_xy]})

    def replan(self, failed, node, hold_xy, t, preds, progress=None):
        """RRT_FLY (time-aware) from the full state ``node`` at time ``t``,
        repairing the latest tree by the predicted sweeps.  Returns the
        CasePlan or None."""
        from ..planning.planner import plan_case, prune_tree, steer_for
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
        seed = int(np.random.default_rng([self.seed, REPLAN_STREAM, k]).integers(0, 2 ** 31))
        self.replans.append({"time": round(float(t), 3), "reason": "obstacle"})
        t0 = time.perf_counter()
        cfg = dc.replace(self.config, planner=dc.replace(pp, rrt=dc.replace(
            pp.rrt, max_time=min(pp.rrt.max_time, pp.mover_plan_time))))
        # Four rotors: the route's failure-aware margin (room for the swing of
        # a loss along the new path) only; if it finds nothing the vehicle
        # holds and retries.  The plain margin would let a loss on the new
        # path swing into a pillar.
        margin = None
        if not failed and (self.info.get("route_margin_m") or 0) > pp.clearance_margin:
            margin = self.info["route_margin_m"]
        # Four rotors: up to planner.replan_candidates plans (seeds derived
        # from this replan's), the one of least planned exposure taken (ties:
        # the shorter), as the route's candidates are ranked - a detour along
        # a wall would leave a loss there no room to swing (case 2 of the
        # mover study).
        n_cand = max(1, pp.replan_candidates) if not failed else 1
        cands = []
        try:
            for c in range(n_cand):
                s_c = seed if c == 0 else \
                    int(np.random.default_rng([seed, CANDIDATE_STREAM, c]).integers(0, 2 ** 31))
                rp_c = plan_case(cfg, self.world, failed, start=node.x[0:2].copy(), seed=s_c,
                                 goal=self.goal, root=root, guides=guides, predictions=preds,
                                 start_time=float(t), progress=progress, margin=margin,
                                 flight_budget=pp.mover_plan_flights)
                if not rp_c.result.success:
                    if c == 0:  # no plan within the budget: hold and retry later
                        rp = rp_c
                        break
                    continue
                e = self.planned_exposure(rp_c) if n_cand > 1 else 0.0
                cands.append((e, rp_c.result.path_length_m, c, rp_c))
        except ValueError as e:  # e.g. the vehicle is inside a pillar's clearance
            self.info["obstacle_replans"].append({"time": float(t), "success": False,
                                                  "message": str(e)})
            return None
        exposures = [round(float(e), 4) for e, _, _, _ in cands]
        if cands:
            rp = min(cands, key=lambda r: r[0:3])[3]
        self.info["obstacle_replans"].append({
            "time": round(float(t), 3), "success": rp.result.success,
            "nodes": rp.result.tree.n, "iterations": rp.result.iterations,
            "edges_simulated": rp.result.edges_simulated, "pruned": pruned, "guides": len(guides),
            "root_matches_converged_hover": steer.last_match["matched"],
            "movers": [p.index for p in preds], "planning_time_s": time.perf_counter() - t0,
            "candidate_exposures": exposures,
            "path": rp.result.waypoints.tolist() if rp.result.success else []})
        if not rp.result.success:
            return None
        self.tree = rp.result.tree
        return rp

    def planned_exposure(self, rp) -> float:
        """The four-rotor exposure of a replanned path, estimated from its
        planned flight (:func:`envelope.planned_exposure`) [-]."""
        from ..envelope import planned_exposure, swing_library
        fl = rp.result.flight()
        if len(fl) < 2:
            return 0.0
        return float(planned_exposure(self.world, fl, swing_library(self.config), self.radius,
                                      self.pp.exposure_margin)["exposure"])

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
        from ..planning.execute import ChunkedFlight
        from ..planning.planner import steer_for, waypoint_targets
        pp = self.pp
        plan = np.asarray(plan, float).reshape(-1, 4)
        wps = np.asarray(waypoints, float).reshape(-1, 2)

        fl = None

        def leg(wp, hold, start, tt, schedule=failures):
            # Each new flight goes on from the last one's heading: a hold
            # keeps the track's heading (the transition swing's axis).
            return ChunkedFlight(self.config, self.world, failed, start, wp, delta,
                                 failures=schedule, t0=tt, hold_on_failure=bool(schedule),
                                 stop_at_goal=stop_at_goal and not hold,
                                 track_yaw_offset=yaw,
                                 previous_heading=None if fl is None else fl.heading())
        def fly_ahead(wp, hold, start, tt):
            """A new leg and its flight ahead (t, x) over flown_preview_time:
            before the loss without the failure schedule (the vehicle cannot
            foresee a loss), the same closed loop otherwise."""
            real = leg(wp, hold, start, tt)
            probe = real
            if failures and tt < t_fail:
                probe = leg(wp, hold, start, tt, schedule=())
            return (real, *probe.preview(tt + pp.flown_preview_time))
        def flown_on():
            """Flown checks on, and within the mission's budget?"""
            return pp.flown_candidates > 0 and self.flown_count < pp.flown_budget
        hold_after = max(0.0, self._look() - pp.flown_preview_time)
        fl = leg(wps[:1] if hold else wps, hold, node, t0)
        k, t, mode, target, t_hold, t_retry, t_block = 0, t0, "plan", None, 0.0, -np.inf, t0
        t_resume = -np.inf  # a resume whose flight failed its check is retried from then [s]
        t_evade = -np.inf  # a flown re-evasion is decided again from then [s]
        t_resumed = -np.inf  # the last resume [s]
        prefix = 0  # 1: the plan leg flying now starts with the way back to the plan
        decided = False  # the transition's hold point chosen (flown)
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
                if fl.held() and not decided:
                    from .manoeuvres import transition_hold
                    decided = True
                    rec = transition_hold(fl, self.world, self.sense(xy, t), self.config)
                    self.info["transition_hold"] = rec
                    if rec is not None:
                        self.flown_count += rec["flown"]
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
                # Blocked: hold where the vehicle is, or evade.  Blocked again
                # within a second of a resume: the next resume waits a
                # mover_time_tolerance (against flip-flopping).
                if t - t_resumed < FLIP_FLOP_S:
                    t_resume = t + pp.mover_time_tolerance
                wps = waypoints_left(fl.waypoints[:, 0:2], fl.view.waypoint_index(), prefix)
                segments.append((label, *fl.trajectory()))
                target, mode, t_hold, t_block = xy, "hold", t, t
                if flown_on():
                    from .manoeuvres import choose
                    cands = self.candidates(preds, xy, t, delta, room)
                    ch = choose(cands, lambda c, cur=cur, t=t: fly_ahead(c[None, :], True, cur, t),
                                self.check(preds, hold_after), pp.clearance_margin,
                                room=room, limit=pp.flown_candidates)
                    target, fl = cands[ch.index].copy(), ch.leg
                    if np.hypot(*(target - xy)) > 1e-9:
                        self.evasions += 1
                    self.record(t, "hold", ch)
                    continue
                if self.threat(preds, xy, target, t, delta) < 0:
                    target, _ = self.evasion(preds, xy, t, delta, room=room)
                    self.evasions += 1
                fl = leg(target[None, :], True, cur, t)
                continue
            # Holding (or evading).  Threatened where it goes: evade again.
            # With flown checks the trigger uses their margins (no delta: the
            # flight itself is checked), so a hold they judge clear is not
            # re-flown every recheck.
            sc = self.threat(preds, xy, target, t, 0.0 if flown_on() else delta)
            if sc < 0 and flown_on() and t < t_evade:
                continue
            if sc < 0 and flown_on():
                from .manoeuvres import choose
                # Staying (this flight, flown on) is the first candidate.
                here = fl
                cands = [None] + list(self.candidates(preds, xy, t, delta, room))

                def fly_c(c, cur=cur, t=t, here=here):
                    if c is None:
                        return (here, *here.preview(t + pp.flown_preview_time))
                    return fly_ahead(c[None, :], True, cur, t)
                ch = choose(cands, fly_c, self.check(preds, hold_after),
                            pp.clearance_margin, room=room, limit=pp.flown_candidates + 1)
                t_evade = t + (pp.flown_recheck_time if ch.clear else pp.mover_hold_time)
                if ch.index > 0:
                    segments.append(("hold (mover)", *fl.trajectory()))
                    target, t_hold, fl = cands[ch.index].copy(), t, ch.leg
                    self.evasions += 1
                    self.record(t, "evade", ch)
                continue
            if sc < 0:
                new = self.re_evade(preds, xy, t, delta, target, sc, room=room)
                if new is not None:
                    segments.append(("hold (mover)", *fl.trajectory()))
                    target, t_hold = new, t
                    self.evasions += 1
                    fl = leg(target[None, :], True, cur, t)
                continue
            # The plan clear again: resume it (back to where it was left).
            if len(plan) and t >= t_resume and \
                    not self.resume_blocked(preds, xy, plan, k, t, delta):
                p0 = plan[k, 1:3]
                near = np.hypot(*(p0 - xy)) <= delta
                back = wps if near else np.vstack([p0[None, :], wps])
                new = None
                # The way back, flown ahead and checked (also past the budget:
                # the way back from an evasion is where the straight model
                # failed, case 1 of the mover study).
                if pp.flown_candidates > 0:
                    new, tt, xx = fly_ahead(back, False, cur, t)
                    fc = self.check(preds, hold_after)(tt, xx)
                    if fc.score(pp.clearance_margin) < 0:
                        t_resume = t + pp.mover_time_tolerance
                        continue
                segments.append(("hold (mover)", *fl.trajectory()))
                until = lengthen(until, t)
                fl, mode = (new if new is not None else leg(back, False, cur, t)), "plan"
                prefix = 0 if near else 1
                self.info["obstacle_resumes"].append(round(float(t), 3))
                t_resumed = t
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
            k, mode, prefix = 0, "plan", 0
            until = lengthen(until, t)
            if not failures and len(f):  # after the loss: time for the new plan
                until = max(until, t + 2.0 * (f[-1, 0] - f[0, 0]) + 20.0)
            fl = leg(wps, False, cur, t)
