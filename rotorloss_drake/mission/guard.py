"""The guard among moving obstacles: sensing along the flight, the plan
checked against the predictions in space and time, hold, evade, resume and
obstacle replans (docs/planning.md, "Moving obstacles")."""

import dataclasses as dc
import time

import numpy as np

from ..envelope import planned_exposure, swing_clearance, swing_library
from ..geometry import densify
from ..planning.movers import (
    TURN_MERGE,
    lane_clearance,
    line_ends,
    predicted_clearance,
    remembered,
    reversing,
    sense,
    turn_point,
)
from ..planning.planner import plan_case, plan_waits, prune_tree, steer_for
from .evasion import approach_clearance, evasion_candidates, evasion_target, sector_order
from .manoeuvres import check_flight, sample_score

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
    otherwise replans (the loop is :func:`.guarded_flight.fly_guarded`;
    docs/planning.md, "Moving obstacles")."""

    def __init__(self, config, world, seed, replans, info, tree, route_margin=None,
                 hover_excursion=None):
        """``info``: the mission's report, which the guard writes its
        records into (it reads no input from it); ``route_margin``: the
        healthy route's failure-aware margin [m] (None: none), kept by the
        four-rotor obstacle replans where it is wider than the clearance
        margin; ``hover_excursion``: the route's swing library's largest
        swing of a loss at hover [m] (None: none)."""
        self.config, self.world, self.seed = config, world, seed
        self.route_margin = route_margin
        # Four rotors: an evasion point keeps room for the swing of a loss
        # there, where one is clear [m] (None: no room kept).
        self.hover_room = (float(hover_excursion) + config.planner.clearance_margin
                           if hover_excursion else None)
        self.planner = config.planner
        self.radius = config.vehicle.radius
        self.replans, self.info = replans, info
        self.tree = tree  # the latest RRT_FLY tree (a copy the repair may prune)
        self.goal = None  # where obstacle replans go [x, y] [m] (None: the world's goal)
        self.n_obstacle = 0  # obstacle replans so far (each one's seed stream)
        self.n_counted = 0  # ... of them counted toward planner.max_obstacle_replans
        self.evasions = 0
        self.plan_start = None  # when the latest replan's plan starts [s] (see replan)
        self.blocked_s = 0.0  # time held for movers, counted against max_blocked_time [s]
        self.known = set()
        self.memory = {}  # mover index -> its last in-range Prediction
        self.last_seen = {}  # mover index -> its Prediction at the latest check in range
        self.turns = {}  # mover index -> turning points seen (K, 2) [m] (planner.mover_turns)
        info["sensed"] = []  # [{time, mover}] each time a mover comes into range
        info["obstacle_replans"] = []
        info["obstacle_resumes"] = []  # times a held vehicle went on with its plan [s]
        if self.planner.mover_turns:
            info["turns_seen"] = []
        info["transition_evasions"] = []  # [{time, to}] hold-point moves in the transition
        info["flown_choices"] = []  # [{time, kind, index, flown, clear, static_m, moving_m}]
        info["transition_hold"] = None  # the flown choice of the transition's hold point
        self.flown_count = 0  # candidate flights flown ahead [-]
        self.budget_spent_s = None  # mission time planner.flown_budget was used up [s]

    def sense(self, xy, t):
        """The movers in range at time ``t`` [s] of a vehicle at ``xy`` [m],
        then those remembered from earlier sightings, widened
        (:func:`movers.remembered`)."""
        preds = sense(self.world.movers, xy, t, self.world.sensing_range,
                      self.planner.mover_horizon, self.planner.mover_reversal,
                      self.planner.mover_reversal_horizon)
        now = {p.index for p in preds}
        for i in sorted(now - self.known):
            self.info["sensed"].append({"time": round(float(t), 3), "mover": int(i)})
        self.known = now
        if self.planner.mover_turns and not self.planner.mover_reversal:
            preds = self.with_turns(preds, t)
        if not self.planner.remember_movers:
            return preds
        return preds + remembered(self.memory, preds, xy, t, self.world.sensing_range,
                                  self.planner.mover_unseen_growth)

    def with_turns(self, preds, t):
        """``preds`` with the turning points seen so far (planner.mover_turns):
        a mover seen one check ago with the opposite velocity turned back in
        between (:func:`movers.turn_point`), recorded in the report's
        ``turns_seen``."""
        gap = 2.0 * self.planner.sense_interval + 1e-9
        out = []
        for p in preds:
            prev = self.last_seen.get(p.index)
            if prev is not None and 0.0 < p.t - prev.t <= gap:
                q = turn_point(prev, p)
                pts = self.turns.get(p.index, np.zeros((0, 2)))
                if q is not None and not np.any(np.hypot(*(pts - q).T) < TURN_MERGE):
                    self.turns[p.index] = np.vstack([pts, q[None, :]])
                    self.info["turns_seen"].append(
                        {"time": round(float(t), 3), "mover": int(p.index),
                         "at": [round(float(v), 3) for v in q]})
            if prev is None or p.t > prev.t:
                self.last_seen[p.index] = p
            ends = line_ends(p.p, p.v, self.turns[p.index]) if p.index in self.turns else None
            out.append(dc.replace(p, ends=ends) if ends is not None else p)
        return out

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
        if not preds or len(plan) == 0:
            return False
        rest = plan[k:]
        eta = t + rest[:, 0] - rest[0, 0]
        near = eta <= t + self.planner.mover_horizon
        if not np.any(near):
            return False
        c = predicted_clearance(preds, eta[near], rest[near, 1:3],
                                self.radius + delta + f * self.planner.mover_margin,
                                f * self.planner.mover_time_tolerance)
        return bool(np.min(c) < 0)

    def _look(self):
        return self.planner.mover_hold_time + self.planner.mover_time_tolerance

    def threat(self, preds, xy, target, t, delta, look=None) -> float:
        """Least predicted clearance [m] of moving from ``xy`` to ``target``
        at evade_speed and holding there over the hold time (or ``look`` s;
        < 0: threatened)."""
        planner = self.planner
        return float(approach_clearance(preds, xy, [target], t, planner.evade_speed,
                                        self._look() if look is None else look,
                                        self.radius + delta + planner.mover_margin,
                                        planner.mover_time_tolerance)[0])

    def static_free(self, need, from_start=False):
        """Does the straight move a -> b keep ``need`` [m] beyond the hull
        from the pillars and walls?  With ``from_start``, a vehicle already
        closer than ``need`` at a may move where it gets no closer (a way
        out from a wall)."""

        def free(a, b):
            z = self.world.altitude
            pts = densify(np.array([[a[0], a[1], z], [b[0], b[1], z]]), self.planner.check_interval)
            c = self.world.clearance(pts, self.radius)
            return bool(np.min(c) >= (min(need, c[0] - 1e-9) if from_start else need))
        return free

    def evasion(self, preds, xy, t, delta, room=None):
        """(target (2,), score [m]) of :func:`.evasion.evasion_target`, the
        straight move keeping ``room`` [m] (default delta + clearance_margin)
        beyond the hull from the pillars and walls; with a larger ``room``
        that leaves nothing clear of the movers, the default one."""
        planner = self.planner
        best = None
        for need in ([room] if room is not None else []) + [delta + planner.clearance_margin]:
            target, score = evasion_target(preds, xy, t, planner.evade_speed, self._look(),
                                    self.radius + delta + planner.mover_margin,
                                    planner.mover_time_tolerance, planner.evade_distance,
                                    self.static_free(need), prefer=planner.mover_margin)
            if score >= 0:
                return target, score
            if best is None or score > best[1]:
                best = (target, score)
        return best

    def re_evade(self, preds, xy, t, delta, current, score, room=None):
        """A new evasion point for a vehicle whose hold point ``current`` is
        threatened (its :meth:`threat` score ``score`` < 0), or None if nothing
        is clearly better (hysteresis of 0.05 m in place and in score)."""
        new, score_new = self.evasion(preds, xy, t, delta, room=room)
        if np.hypot(*(new - current)) > REEVADE_HYSTERESIS_M and \
                (score_new >= 0 or score_new > score + REEVADE_HYSTERESIS_M):
            return new
        return None

    def resume_blocked(self, preds, xy, plan, k, t, delta) -> bool:
        """Would flying back from ``xy`` to plan sample k (straight, at
        evade_speed) and then the rest of the plan meet the predictions
        or, on the way back, a pillar or wall?"""
        planner = self.planner
        p0 = plan[k, 1:3]
        back = float(np.hypot(*(p0 - xy)))
        if back > 1e-3:
            if not self.static_free(delta + planner.clearance_margin)(xy, p0):
                return True
            c = approach_clearance(preds, xy, [p0], t, planner.evade_speed, 0.0,
                                   self.radius + delta + planner.mover_margin,
                                   planner.mover_time_tolerance,
                                   n=max(2, int(np.ceil(back / 0.1)) + 1))
            if c[0] < 0:
                return True
        return self.route_blocked(preds, plan, k, t + back / planner.evade_speed, delta,
                                  strict=True)

    def candidates(self, preds, xy, t, delta, room=None, speed=None):
        """Hold and evasion points for a vehicle at ``xy``, best first by the
        straight-move model (:func:`.evasion.evasion_candidates`); the flown
        check decides among the first ``planner.flown_candidates``.  With
        ``room`` [m] (four rotors), points whose hull keeps that much from
        the pillars and walls (the swing of a loss during the hold) come
        first within each of the model's groups (clear beyond the mover
        margin, clear, not clear).  Then interleaved by heading sector
        (``planner.flown_candidate_sectors``, :func:`.evasion.sector_order`).
        With ``planner.hold_out_of_lanes``, the points that the model finds
        clear and that keep clear of every mover's lane
        (:func:`.movers.lane_clearance`) are then moved to the front, in
        that order.  ``speed`` [m/s]: the model's approach speed (None:
        ``planner.evade_speed``)."""
        planner = self.planner
        speed = planner.evade_speed if speed is None else float(speed)
        cand, score = evasion_candidates(preds, xy, t, speed, self._look(),
                                         self.radius + delta + planner.mover_margin,
                                         planner.mover_time_tolerance, planner.evade_distance,
                                         self.static_free(delta + planner.clearance_margin,
                                                          from_start=True),
                                         prefer=planner.mover_margin)
        if room is not None and len(cand):
            z = np.full((len(cand), 1), self.world.altitude)
            short = self.world.clearance(np.hstack([cand, z]), self.radius) < room
            group = np.where(score >= planner.mover_margin, 0, np.where(score >= 0, 1, 2))
            order = np.lexsort((np.arange(len(cand)), short, group))
            cand, score = cand[order], score[order]
        order = sector_order(cand, xy, planner.flown_candidate_sectors)
        cand, score = cand[order], score[order]
        if planner.hold_out_of_lanes and preds and len(cand):
            # The clear points out of every lane first, in that order.
            out = (lane_clearance(preds, cand, self.radius + delta + planner.mover_margin)
                   >= 0) & (score >= 0)
            cand = cand[np.argsort(~out, kind="stable")]
        return cand

    def check(self, preds, hold_after=0.0, swing=False, hold=False):
        """The flown check of a candidate's flight (t, x) against the field
        and ``preds`` (:func:`manoeuvres.check_flight`).  ``swing`` (a
        four-rotor flight) with ``planner.flown_exposure``: also the swing
        of a loss anywhere along it, against the field and ``preds``
        (:func:`envelope.swing_clearance`, beyond ``planner.exposure_margin``).
        ``hold`` (a hold or evasion candidate) with
        ``planner.hold_reversal_horizon`` > 0: the movers in range may
        reverse within that horizon (:func:`.movers.reversing`)."""
        planner = self.planner
        if hold and planner.hold_reversal_horizon > 0:
            preds = reversing(preds, planner.hold_reversal_horizon)
        sw = None
        if swing and planner.flown_exposure:
            lib = swing_library(self.config)

            def sw(t, x):
                return swing_clearance(self.world, t, x, lib, self.radius, preds) - \
                    planner.exposure_margin

        def f(t, x):
            self.count_flown(1, t[0] if len(t) else np.nan)
            return check_flight(self.world, preds, t, x, self.radius, planner.mover_margin,
                                planner.mover_time_tolerance, planner.check_interval,
                                hold_after=hold_after, swing=sw)
        return f

    def count_flown(self, n: int, t: float) -> None:
        """Count ``n`` candidate flights flown at mission time ``t`` [s],
        noting when ``planner.flown_budget`` is used up (after it the
        straight-move model alone decides)."""
        self.flown_count += int(n)
        if self.budget_spent_s is None and self.flown_count >= self.planner.flown_budget:
            self.budget_spent_s = round(float(t), 3)

    def blocked_extra(self, failed) -> int:
        """How many more candidates a hold or evasion flies when none of the
        first is clear (``planner.flown_candidates_blocked``); a vehicle with
        rotors ``failed`` lost only with ``planner.emergency_damaged``."""
        if tuple(failed) and not self.planner.emergency_damaged:
            return 0
        return int(self.planner.flown_candidates_blocked)

    def emergency_config(self):
        """The configuration of a four-rotor emergency leg: the cruise limit
        raised to ``planner.emergency_cruise_speed`` (made once)."""
        if getattr(self, "_emergency_config", None) is None:
            c = self.config
            pos = dc.replace(c.controller.position,
                             cruise_speed=float(self.planner.emergency_cruise_speed))
            self._emergency_config = dc.replace(
                c, controller=dc.replace(c.controller, position=pos))
        return self._emergency_config

    def score_bound(self, preds):
        """``bound(t, x) -> float``: an upper bound from flight samples on the
        score that :meth:`check` gives a flight containing them, with the
        clearance margin as the static need (:func:`manoeuvres.sample_score`)."""
        planner = self.planner

        def bound(t, x):
            return sample_score(self.world, preds, t, x, self.radius, planner.mover_margin,
                                planner.mover_time_tolerance, planner.clearance_margin)
        return bound

    def record(self, t, kind, choice):
        """Note a flown choice in the report."""
        c = choice.check
        rec = {
            "time": round(float(t), 3), "kind": kind, "index": int(choice.index),
            "flown": int(choice.flown), "clear": bool(choice.clear),
            "static_m": round(float(c.static_m), 4),
            "moving_m": None if not np.isfinite(c.moving_m) else round(float(c.moving_m), 4),
            "to": [round(float(v), 3) for v in c.end_xy]}
        if choice.emergency:  # (only then: the reports of the lever off are unchanged)
            rec["emergency"] = True
        self.info["flown_choices"].append(rec)

    def replan(self, failed, node, hold_xy, t, preds, progress=None, hold_flight=None):
        """RRT_FLY (time-aware) from the full state ``node`` at time ``t``,
        repairing the latest tree by the predicted sweeps.  Returns the
        CasePlan or None.  With ``hold_flight`` (the hold at ``hold_xy``
        flying now) and ``planner.settle_prediction_time``, a root that is
        not the converged hover is replaced by the one the hold is predicted
        to reach (:meth:`predicted_settle`); ``self.plan_start`` is the time
        the plan starts [s] (``t``, or then that of the predicted root)."""
        planner = self.planner
        steer = steer_for(self.config, failed, self.world.altitude)
        guides = np.zeros((0, 2))
        pruned = 0
        if self.tree is not None:
            tr = dc.replace(self.tree, valid=list(self.tree.valid))
            guides, pruned = prune_tree(tr, self.world, self.radius, planner.clearance_margin,
                                        planner.check_interval, sweeps=preds)
        root = steer.as_library_node(node, hold_xy)
        settled = steer.last_match["matched"]
        errors = {k: round(float(v), 4) for k, v in steer.last_match.items() if k != "matched"}
        self.plan_start = start = float(t)
        predicted = None
        if not settled and hold_flight is not None and planner.settle_prediction_time > 0:
            predicted = self.predicted_settle(steer, hold_flight, hold_xy, t, preds)
            if predicted is not None:
                root, start = predicted
        k = self.n_obstacle
        self.n_obstacle += 1
        self.n_counted += 1
        seed = int(np.random.default_rng([self.seed, REPLAN_STREAM, k]).integers(0, 2 ** 31))
        self.replans.append({"time": round(float(t), 3), "reason": "obstacle"})
        t0 = time.perf_counter()
        cfg = dc.replace(self.config, planner=dc.replace(planner, rrt=dc.replace(
            planner.rrt, max_time=min(planner.rrt.max_time, planner.mover_plan_time))))
        # Four rotors: the route's failure-aware margin (room for the swing of
        # a loss along the new path) only; if it finds nothing the vehicle
        # holds and retries.  The plain margin would let a loss on the new
        # path swing into a pillar.
        margin = None
        if not failed and (self.route_margin or 0) > planner.clearance_margin:
            margin = self.route_margin
        # Four rotors: up to planner.replan_candidates plans (seeds derived
        # from this replan's), the one of least planned exposure taken (ties:
        # the shorter), as the route's candidates are ranked - a detour along
        # a wall would leave a loss there no room to swing (case 2 of the
        # mover study).
        n_cand = max(1, planner.replan_candidates) if not failed else 1
        cands = []
        try:
            for c in range(n_cand):
                s_c = seed if c == 0 else \
                    int(np.random.default_rng([seed, CANDIDATE_STREAM, c]).integers(0, 2 ** 31))
                candidate = plan_case(cfg, self.world, failed, start=root.x[0:2].copy(), seed=s_c,
                                 goal=self.goal, root=root, guides=guides, predictions=preds,
                                 start_time=start, progress=progress, margin=margin,
                                 flight_budget=planner.mover_plan_flights,
                                 waits=planner.replan_waits)
                if not candidate.result.success:
                    if c == 0:  # no plan within the budget: hold and retry later
                        case_plan = candidate
                        break
                    continue
                e = self.planned_exposure(candidate) if n_cand > 1 else 0.0
                cands.append((e, candidate.result.path_length_m, c, candidate))
        except ValueError as e:  # e.g. the vehicle is inside a pillar's clearance
            self.info["obstacle_replans"].append({"time": float(t), "success": False,
                                                  "message": str(e)})
            return None
        exposures = [round(float(e), 4) for e, _, _, _ in cands]
        if cands:
            case_plan = min(cands, key=lambda r: r[0:3])[3]
        self.info["obstacle_replans"].append({
            "time": round(float(t), 3), "success": case_plan.result.success,
            "nodes": case_plan.result.tree.n, "iterations": case_plan.result.iterations,
            "edges_simulated": case_plan.result.edges_simulated, "pruned": pruned,
            "guides": len(guides),
            "root_matches_converged_hover": settled,
            "root_match_errors": errors,
            **({"predicted_settle_s": round(start - float(t), 3) if predicted else None}
               if hold_flight is not None and planner.settle_prediction_time > 0 else {}),
            "movers": [p.index for p in preds], "planning_time_s": time.perf_counter() - t0,
            "candidate_exposures": exposures,
            **({"waits_tried": case_plan.result.waits_tried,
                "waits_s": [round(float(b - a), 3) for a, b in plan_waits(case_plan)]}
               if planner.replan_waits else {}),
            "path": case_plan.result.waypoints.tolist() if case_plan.result.success else []})
        if not case_plan.result.success:
            if not (planner.count_unsettled_failures or settled):
                self.n_counted -= 1  # (planner.count_unsettled_failures false)
            return None
        self.tree = case_plan.result.tree
        self.plan_start = start
        return case_plan

    def predicted_settle(self, steer, flight, hold_xy, t, preds):
        """(library root, its time [s]) of the converged hover that the hold
        ``flight`` at ``hold_xy`` is predicted to reach: the flight flown
        ahead (:meth:`ChunkedFlight.preview`) for
        ``planner.settle_prediction_time``, the first sense time
        (``t`` + k ``sense_interval``) whose state :meth:`SimulatorSteer.match`
        accepts, the hold up to there clear of the field and ``preds`` by
        the flown check; None if there is no such time."""
        planner = self.planner
        si = planner.sense_interval
        tt, xx = flight.preview(t + planner.settle_prediction_time)
        n = int(np.floor(planner.settle_prediction_time / si + 1e-9))
        for g in t + si * np.arange(1, n + 1):
            i = int(np.searchsorted(tt, g - 1e-6))
            if i >= len(tt):
                return None
            ok, psi, _ = steer.match(xx[:, i], hold_xy)
            if not ok:
                continue
            c = self.check(preds)(tt[:i + 1], xx[:, :i + 1])
            if c.score(planner.clearance_margin) < 0:
                return None
            return steer.predicted_node(xx[:, i], hold_xy, psi), float(tt[i])
        return None

    def planned_exposure(self, case_plan) -> float:
        """The four-rotor exposure of a replanned path, estimated from its
        planned flight (:func:`envelope.planned_exposure`) [-]."""
        fl = case_plan.result.flight()
        if len(fl) < 2:
            return 0.0
        return float(planned_exposure(self.world, fl, swing_library(self.config), self.radius,
                                      self.planner.exposure_margin)["exposure"])
