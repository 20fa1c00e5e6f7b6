"""The guarded flight: a plan flown in chunks among the movers by the
:class:`~.guard.Guard` that senses them - hold, evade, resume, replan
(docs/planning.md, "Moving obstacles")."""

import numpy as np

from ..config import flown_config
from ..planning.execute import ChunkedFlight
from ..planning.planner import plan_waits, steer_for, waypoint_releases, waypoint_targets
from .guard import FLIP_FLOP_S, waypoints_left
from .manoeuvres import choose, transition_hold
from .on_loss import LOSS_TIME_FACTOR, LOSS_TIME_SLACK_S


def on_schedule(plan, k, t, waits, release, index):
    """Plan sample ``k`` (the nearest to the vehicle) kept on the plan's
    waits: ``release`` is the flying leg's (its waypoints' release times
    [s]) and ``index`` the waypoint it heads for.  At a wait not yet over
    (the leg at its waypoint before the release time), the wait's sample at
    time ``t`` [s]: the rest of the plan is timed from the wait's planned
    end.  Short of a wait still ahead, no sample beyond the wait's start:
    the samples after it lie where the wait is, and would time the rest as
    if the wait were flown already."""
    ahead = [i for i in range(int(index), len(release)) if release[i] > t]
    if not ahead or not waits:
        return k
    i = ahead[0]
    a, b = min(waits, key=lambda w: abs(w[1] - release[i]))
    if abs(b - release[i]) > 1e-6:
        return k
    if i == int(index):
        j = int(np.searchsorted(plan[:, 0], min(max(t, a), b) - 1e-9))
        return min(j, len(plan) - 1)
    return min(k, int(np.searchsorted(plan[:, 0], a - 1e-9)))


def fly_guarded(guard, failed, node, t0, waypoints, plan, delta, until, segments, label,
                failures=(), t_fail=np.inf, yaw=None, stop_at_goal=True, progress=None,
                hold=False, release=None, waits=()):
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
    first waypoint (after a failed replan; the plan may be empty).
    ``release`` ((N,) [s]): the plan's waits, the time before which the
    vehicle may not leave each waypoint (-inf: none); ``waits``: the
    plan's wait intervals [(start, end)] [s], so that the running check
    times the rest of the plan from the wait's end."""
    made = []  # every flight built, closed on the way out (memory)
    try:
        return _fly_guarded(guard, failed, node, t0, waypoints, plan, delta, until, segments,
                            label, failures, t_fail, yaw, stop_at_goal, progress, hold,
                            release, waits, made)
    finally:
        for f in made:  # what the mission keeps of them are copies
            f.close()


def _fly_guarded(guard, failed, node, t0, waypoints, plan, delta, until, segments, label,
                 failures, t_fail, yaw, stop_at_goal, progress, hold, release, waits, made):
    """:func:`fly_guarded`'s loop; every flight it builds goes into ``made``."""
    planner = guard.planner
    plan = np.asarray(plan, float).reshape(-1, 4)
    wps = np.asarray(waypoints, float).reshape(-1, 2)
    rel = np.full(len(wps), -np.inf) if release is None else np.asarray(release, float).copy()
    waits = list(waits)

    fl = None

    def leg(wp, hold, start, tt, schedule=failures, rl=None, fast=False):
        # Each new flight goes on from the last one's heading: a hold
        # keeps the track's heading (the transition swing's axis).  ``fast``:
        # a four-rotor emergency leg (planner.emergency_cruise_speed).
        made.append(ChunkedFlight(flown_config(guard.emergency_config() if fast else guard.config),
                                  guard.world, failed, start, wp, delta,
                             failures=schedule, t0=tt, hold_on_failure=bool(schedule),
                             stop_at_goal=stop_at_goal and not hold,
                             track_yaw_offset=yaw,
                             previous_heading=None if fl is None else fl.heading(),
                             release=None if hold else rl))
        return made[-1]
    def fly_ahead(wp, hold, start, tt, rl=None, stop=None, fast=False):
        """A new leg and its flight ahead (t, x) over flown_preview_time:
        before the loss without the failure schedule (the vehicle cannot
        foresee a loss), the same closed loop otherwise; ``stop``: see
        ChunkedFlight.preview."""
        real = leg(wp, hold, start, tt, rl=rl, fast=fast)
        probe = real
        if failures and tt < t_fail:
            probe = leg(wp, hold, start, tt, schedule=(), rl=rl, fast=fast)
        return (real, *probe.preview(tt + planner.flown_preview_time, stop=stop))
    def emergency(preds, xy, cur, t):
        """choose's emergency (nothing flown is clear): a four-rotor vehicle
        with planner.emergency_cruise_speed flies candidates ranked at that
        speed, with its cruise limit raised to it (None: the next candidates
        at the cruise limit)."""
        if failed or planner.emergency_cruise_speed <= 0:
            return None
        def more():
            cands = guard.candidates(preds, xy, t, delta, room,
                                     speed=planner.emergency_cruise_speed)
            return cands, lambda c, stop: fly_ahead(c[None, :], True, cur, t, stop=stop,
                                                    fast=True)
        return more
    def hold_probe(start, tt):
        """The hold flying now, for guard.replan's predicted converged hover
        (None: planner.settle_prediction_time off); before the loss a copy
        without the failure schedule (the vehicle cannot foresee a loss)."""
        if planner.settle_prediction_time <= 0:
            return None
        if failures and tt < t_fail:
            return leg(target[None, :], True, start, tt, schedule=())
        return fl
    def flown_on():
        """Flown checks on, and within the mission's budget?"""
        return planner.flown_candidates > 0 and guard.flown_count < planner.flown_budget
    hold_after = max(0.0, guard._look() - planner.flown_preview_time)
    extra = guard.blocked_extra(failed)
    fl = leg(wps[:1] if hold else wps, hold, node, t0, rl=rel)
    k, t, mode, target, t_hold, t_retry, t_block = 0, t0, "plan", None, 0.0, -np.inf, t0
    t_resume = -np.inf  # a resume whose flight failed its check is retried from then [s]
    t_evade = -np.inf  # a flown re-evasion is decided again from then [s]
    t_resumed = -np.inf  # the last resume [s]
    pending = None  # (plan, its start [s], t_hold) of a replan from a predicted hover
    prefix = 0  # 1: the plan leg flying now starts with the way back to the plan
    decided = False  # the transition's hold point chosen (flown)
    if hold:
        mode, target, t_retry = "hold", wps[0].copy(), t0 + planner.mover_hold_time
    extend = not failures  # phase A ends with the failure transition, not later
    # Four rotors: an evasion point keeps room for the swing of a loss
    # there (the swing library's hover excursion), where one is clear.
    room = None if failed else guard.hover_room

    def lengthen(until_, t_now):
        """``until_`` lengthened by the time held since t_block, within the budget."""
        if not extend:
            return until_
        dt = min(t_now - t_block, max(0.0, planner.max_blocked_time - guard.blocked_s))
        guard.blocked_s += dt
        return until_ + dt

    while True:
        # While held the limit is the nominal one plus what is left of the budget.
        lim = until if mode == "plan" or not extend else \
            until + max(0.0, planner.max_blocked_time - guard.blocked_s)
        reason = fl.advance_to(min(t + planner.sense_interval, lim))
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
                decided = True
                guard.info["detection"] = fl.detection()
                rec = transition_hold(fl, guard.world, guard.sense(xy, t), guard.config)
                guard.info["transition_hold"] = rec
                if rec is not None:
                    guard.count_flown(rec["flown"], t)
                if planner.transition_flown_evasion:
                    t_evade = t + planner.flown_recheck_time
            if fl.held():
                preds, hp = guard.sense(xy, t), fl.hold_point()
                score = guard.threat(preds, xy, hp, t, delta)
                if score < 0 and planner.transition_flown_evasion:
                    # The hold point threatened by the straight-move model:
                    # decided again by the transition's flown search, from
                    # now, at most every flown_recheck_time.
                    if t >= t_evade:
                        t_evade = t + planner.flown_recheck_time
                        rec = transition_hold(fl, guard.world, preds, guard.config)
                        if rec is not None:
                            guard.count_flown(rec["flown"], t)
                            if rec["to"] != rec["from"]:
                                guard.evasions += 1
                                guard.info["transition_evasions"].append(
                                    {"time": round(float(t), 3), "to": rec["to"], "flown": True})
                    continue
                new = None if score >= 0 else \
                    guard.re_evade(preds, xy, t, delta, hp, score, room=planner.hold_clearance)
                if new is not None:
                    fl.move_hold(new)
                    guard.evasions += 1
                    guard.info["transition_evasions"].append(
                        {"time": round(float(t), 3),
                         "to": [round(float(v), 3) for v in new]})
            continue
        preds = guard.sense(xy, t)
        if mode == "plan":
            k = on_schedule(plan, guard.remaining(plan, xy, k), t, waits, fl.release,
                            fl.view.waypoint_index())
            # Blocked: the plan as timed, or - whatever the plan's timing,
            # which the stop-and-go flight may lag - the vehicle where it
            # is now over the next sense_interval + mover_time_tolerance.
            if not guard.route_blocked(preds, plan, k, t, delta) and \
                    guard.threat(preds, xy, xy, t, delta, look=planner.sense_interval) >= 0:
                continue
            # Blocked: hold where the vehicle is, or evade.  Blocked again
            # within a second of a resume: the next resume waits a
            # mover_time_tolerance (against flip-flopping).
            if t - t_resumed < FLIP_FLOP_S:
                t_resume = t + planner.mover_time_tolerance
            wps = waypoints_left(fl.waypoints[:, 0:2], fl.view.waypoint_index(), prefix)
            rel = fl.release[len(fl.release) - len(wps):]
            segments.append((label, *fl.trajectory()))
            target, mode, t_hold, t_block = xy, "hold", t, t
            if flown_on():
                cands = guard.candidates(preds, xy, t, delta, room)
                ch = choose(cands, lambda c, stop, cur=cur, t=t:
                            fly_ahead(c[None, :], True, cur, t, stop=stop),
                            guard.check(preds, hold_after, swing=room is not None, hold=True),
                            planner.clearance_margin, room=room, limit=planner.flown_candidates,
                            extra=extra,
                            bound=guard.score_bound(preds),
                            emergency=emergency(preds, xy, cur, t))
                target, fl = np.asarray(ch.candidate, float).copy(), ch.leg
                if np.hypot(*(target - xy)) > 1e-9:
                    guard.evasions += 1
                guard.record(t, "hold", ch)
                continue
            if guard.threat(preds, xy, target, t, delta) < 0:
                target, _ = guard.evasion(preds, xy, t, delta, room=room)
                guard.evasions += 1
            fl = leg(target[None, :], True, cur, t)
            continue
        # Holding (or evading).  Threatened where it goes: evade again.
        # With flown checks the trigger uses their margins (no delta: the
        # flight itself is checked), so a hold they judge clear is not
        # re-flown every recheck.
        score = guard.threat(preds, xy, target, t, 0.0 if flown_on() else delta)
        if score < 0 and flown_on() and t < t_evade:
            continue
        if score < 0 and flown_on():
            # Staying (this flight, flown on) is the first candidate.
            here = fl
            cands = [None] + list(guard.candidates(preds, xy, t, delta, room))

            def fly_c(c, stop, cur=cur, t=t, here=here):
                if c is None:
                    return (here, *here.preview(t + planner.flown_preview_time, stop=stop))
                return fly_ahead(c[None, :], True, cur, t, stop=stop)
            ch = choose(cands, fly_c,
                        guard.check(preds, hold_after, swing=room is not None, hold=True),
                        planner.clearance_margin, room=room, limit=planner.flown_candidates + 1,
                        extra=extra,
                        bound=guard.score_bound(preds),
                        emergency=emergency(preds, xy, cur, t))
            t_evade = t + (planner.flown_recheck_time if ch.clear else planner.mover_hold_time)
            if ch.candidate is not None:
                segments.append(("hold (mover)", *fl.trajectory()))
                target, t_hold, fl = np.asarray(ch.candidate, float).copy(), t, ch.leg
                guard.evasions += 1
                guard.record(t, "evade", ch)
            continue
        if score < 0:
            new = guard.re_evade(preds, xy, t, delta, target, score, room=room)
            if new is not None:
                segments.append(("hold (mover)", *fl.trajectory()))
                target, t_hold = new, t
                guard.evasions += 1
                fl = leg(target[None, :], True, cur, t)
            continue
        # The plan clear again: resume it (back to where it was left).
        if len(plan) and t >= t_resume and \
                not guard.resume_blocked(preds, xy, plan, k, t, delta):
            p0 = plan[k, 1:3]
            near = np.hypot(*(p0 - xy)) <= delta
            back = wps if near else np.vstack([p0[None, :], wps])
            rl = rel if near else np.concatenate([[-np.inf], rel])
            new = None
            # The way back, flown ahead and checked (also past the budget:
            # the way back from an evasion is where the straight model
            # failed, case 1 of the mover study).
            if planner.flown_candidates > 0:
                # (stopped once it fails: taken only if it passes in full)
                ub = guard.score_bound(preds)
                new, tt, xx = fly_ahead(back, False, cur, t, rl=rl,
                                        stop=lambda t_, x_, ub=ub: ub(t_, x_) < 0)
                fc = guard.check(preds, hold_after)(tt, xx)
                if fc.score(planner.clearance_margin) < 0:
                    t_resume = t + planner.mover_time_tolerance
                    continue
            segments.append(("hold (mover)", *fl.trajectory()))
            until = lengthen(until, t)
            fl, mode = (new if new is not None else leg(back, False, cur, t, rl=rl)), "plan"
            prefix = 0 if near else 1
            guard.info["obstacle_resumes"].append(round(float(t), 3))
            t_resumed = t
            continue
        case_plan = None
        if pending is not None:
            # A plan from the predicted converged hover: hold on until its
            # start, unless the hold point has moved since (an evasion).
            if pending[2] != t_hold:
                pending = None
            elif t < pending[1] - 1e-9:
                continue
            else:
                case_plan, pending = pending[0], None
        if case_plan is None:
            if guard.n_counted >= planner.max_obstacle_replans or t < t_retry:
                continue
            steer = steer_for(guard.config, failed, guard.world.altitude)
            steer.as_library_node(cur, target)
            if not (steer.last_match["matched"] or t - t_hold >= planner.replan_unsettled_after):
                continue
            case_plan = guard.replan(failed, cur, target, t, preds, progress,
                                     hold_flight=hold_probe(cur, t))
            if case_plan is None:
                t_retry = t + planner.mover_hold_time  # hold on; retry later
                continue
            if guard.plan_start > t + 1e-9:
                # Planned from the converged hover the hold reaches then.
                pending = (case_plan, guard.plan_start, t_hold)
                continue
        segments.append(("hold (mover)", *fl.trajectory()))
        label = "replanned path (mover, rotors lost)" if failed else "replanned path (mover)"
        wps, rel = waypoint_targets(case_plan), waypoint_releases(case_plan)
        waits = plan_waits(case_plan)
        if len(wps) == 0:
            wps, rel = np.asarray(case_plan.goal, float)[None, :], np.array([-np.inf])
        f = case_plan.result.flight()
        plan = np.column_stack([f[:, 0] - f[0, 0] + t, f[:, 1:4]]) if len(f) else \
            np.zeros((0, 4))
        k, mode, prefix = 0, "plan", 0
        until = lengthen(until, t)
        if not failures and len(f):  # after the loss: time for the new plan
            until = max(until, t + LOSS_TIME_FACTOR * (f[-1, 0] - f[0, 0]) + LOSS_TIME_SLACK_S)
        fl = leg(wps, False, cur, t, rl=rel)
