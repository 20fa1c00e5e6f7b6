"""Flown manoeuvres: the motions the mission decides on at run time - a hold,
an evasion, the way back to a plan, the failure transition's hold point -
chosen among candidates that the closed loop flies ahead from the current
full state, each checked at the times its flight passes against the pillars,
walls and predicted movers, as RRT_FLY's edges are (docs/planning.md,
"Flown manoeuvres").

A candidate's flight is the very diagram that will fly it (a fresh
:class:`~rotorloss_drake.planning.execute.ChunkedFlight` leg, or a clone of
the running one's context), so what is flown is what was checked, up to the
predictions' error.
"""

import dataclasses as dc
from typing import Callable, Optional, Sequence

import numpy as np

from ..geometry import densify
from ..planning.movers import Prediction, predicted_clearance
from ..planning.world import World


@dc.dataclass
class FlownCheck:
    """What one flown candidate keeps clear of."""

    static_m: float  # least hull clearance to the pillars and walls [m]
    moving_m: float  # least hull clearance to the predictions, beyond the margin [m] (inf: none)
    end_xy: np.ndarray  # where the flight is at the end of the preview [m]
    # Four rotors, with planner.flown_exposure: the least predicted clearance
    # of a loss along the flight beyond planner.exposure_margin [m]
    # (envelope.swing_clearance; None: not computed).
    swing_m: Optional[float] = None

    def roomy(self, room: Optional[float]) -> bool:
        """Room for the swing of a loss: the predicted swings clear (when
        computed), else ``room`` [m] from the pillars and walls (None: no
        room asked)."""
        if room is None:
            return True
        if self.swing_m is not None:
            return self.swing_m >= 0
        return self.static_m >= room

    def score(self, static_need: float) -> float:
        """The smaller of the static clearance beyond ``static_need`` [m] and
        the moving one (>= 0: the candidate is clear)."""
        return float(min(self.static_m - static_need, self.moving_m))


def check_flight(world: World, preds: Sequence[Prediction], t, x, radius: float,
                 margin: float, tolerance: float, interval: float,
                 hold_after: float = 0.0, swing=None) -> FlownCheck:
    """Check a flight (t (N,) [s], x (17, N)) of a hull of ``radius`` [m]
    against the static field (densified to ``interval`` [m]) and the
    predictions (radius + ``margin``, times widened by ``tolerance`` [s]),
    the vehicle then staying at its last position ``hold_after`` s more.
    ``swing(t, x) -> float``: the flight's :attr:`FlownCheck.swing_m`."""
    p = np.asarray(x[0:3], float).T
    pts = densify(p, interval) if len(p) > 1 else p
    static = float(np.min(world.clearance(pts, radius)))
    moving = np.inf
    if preds:
        tt, xy = np.asarray(t, float), p[:, 0:2]
        if hold_after > 0:
            extra = tt[-1] + np.linspace(0.0, hold_after, 8)[1:]
            tt = np.concatenate([tt, extra])
            xy = np.vstack([xy, np.repeat(xy[-1:], len(extra), axis=0)])
        moving = float(np.min(predicted_clearance(preds, tt, xy, radius + margin, tolerance)))
    return FlownCheck(static, moving, p[-1, 0:2].copy(),
                      None if swing is None else float(swing(t, x)))


@dc.dataclass
class Choice:
    """The candidate taken: its index, its flight object (a leg ready to
    fly, not advanced), its check, and how many candidates were flown."""

    index: int
    leg: object
    check: FlownCheck
    flown: int
    clear: bool  # did it pass (score >= 0)?
    candidate: object = None  # the candidate taken
    emergency: bool = False  # one of the emergency candidates (``extra_candidates``)?


def choose(candidates: Sequence, fly: Callable, check: Callable, static_need: float,
           room: Optional[float] = None, limit: int = 4, extra: int = 0,
           bound: Optional[Callable] = None,
           emergency: Optional[Callable] = None) -> Optional[Choice]:
    """The first of ``candidates`` (at most ``limit`` flown) whose flight
    ``fly(candidate) -> (leg, t, x)`` passes ``check(t, x) -> FlownCheck``
    with ``static_need`` [m] - and, with ``room`` [m], has room for the
    swing of a loss (four rotors: :meth:`FlownCheck.roomy`).  Failing
    the room, the first that passes without it; failing that, with
    ``extra`` > 0, up to that many more candidates are flown, the first that
    passes taken (an emergency: nothing the model ranked first is clear in
    flight); failing that, the one with the best score (``clear`` False).
    None if there are no candidates.

    ``emergency() -> (candidates, fly)``: the emergency's candidates and
    how they are flown (None: the next of ``candidates``, flown by ``fly``;
    a four-rotor vehicle may fly them faster, ``planner.emergency_cruise_speed``).
    Their :attr:`Choice.index` counts on from ``limit``.

    ``bound(t, x) -> float`` (an upper bound on the score from samples,
    :func:`sample_score`): a candidate's flight stops, ``fly(candidate,
    stop)``, once it can neither pass nor beat the best score flown so far -
    the same choice as flying each in full."""
    tried = []  # (score, index, leg, check, candidate, emergency)
    candidates = list(candidates)
    limit = max(1, int(limit))

    def fly_one(c, fly=fly):
        if bound is None or not tried:
            return fly(c) if bound is None else fly(c, None)
        beat = min(0.0, max(r[0] for r in tried))
        return fly(c, lambda t, x: bound(t, x) < beat)
    for i, c in enumerate(candidates[:limit]):
        leg, t, x = fly_one(c)
        fc = check(t, x)
        s = fc.score(static_need)
        if s >= 0 and fc.roomy(room):
            return Choice(i, leg, fc, len(tried) + 1, True, c)
        tried.append((s, i, leg, fc, c, False))
    if extra > 0 and not any(r[0] >= 0 for r in tried):
        more, fly_more, urgent = candidates[limit:], fly, False
        if emergency is not None:
            more, fly_more = emergency()
            more, urgent = list(more), True
        for i, c in enumerate(more[:int(extra)], start=limit):
            leg, t, x = fly_one(c, fly_more)
            fc = check(t, x)
            s = fc.score(static_need)
            tried.append((s, i, leg, fc, c, urgent))
            if s >= 0:
                return Choice(i, leg, fc, len(tried), True, c, urgent)
    if not tried:
        return None
    ok = [r for r in tried if r[0] >= 0]
    s, i, leg, fc, c, urgent = ok[0] if ok else max(tried, key=lambda r: r[0])
    return Choice(i, leg, fc, len(tried), s >= 0, c, urgent)


def transition_candidates(hold_xy, world: World, radius: float, shift: float, n: int):
    """The retreat hold point and up to ``n`` points ``shift`` [m] (then
    2 ``shift``) away on 8 headings, those whose hull is inside the field
    left out; the retreat point first, then by their static clearance."""
    hold_xy = np.asarray(hold_xy, float)
    a = 2.0 * np.pi * np.arange(8) / 8
    ring = np.column_stack([np.cos(a), np.sin(a)])
    pts = np.vstack([hold_xy + shift * ring, hold_xy + 2.0 * shift * ring])
    z = np.full((len(pts), 1), world.altitude)
    clear = world.clearance(np.hstack([pts, z]), radius)
    order = np.argsort(-clear, kind="stable")
    order = order[clear[order] > 0][:max(0, int(n))]
    return np.vstack([hold_xy[None, :], pts[order]])


def sample_score(world: World, preds, t, x, radius: float, margin: float, tolerance: float,
                 static_need: float = 0.0) -> float:
    """An upper bound [m] on :func:`check_flight`'s score (``FlownCheck.score``
    with ``static_need``) of any flight that contains the samples (t, x): their
    own least clearance to the field and to ``preds``, without densifying (a
    densified path, more samples or a hold after only lower it)."""
    p = np.asarray(x[0:3], float).T
    c = float(np.min(world.clearance(p, radius))) - static_need
    if preds:
        c = min(c, float(np.min(predicted_clearance(preds, t, p[:, 0:2], radius + margin,
                                                    tolerance))))
    return c


def transition_hold(flight, world: World, preds, config, look: Optional[float] = None):
    """Choose the failure transition's hold point for a ``flight``
    (ChunkedFlight) that has just frozen its set-point: the retreat point
    unless its flown transition comes within
    ``planner.transition_search_clearance`` of the field or a predicted
    mover, else the candidate of :func:`transition_candidates` whose flown
    transition keeps most clearance.  Moves the hold point and returns a
    record {time, from, to, score_m, flown} (None if kept without search)."""
    planner = config.planner
    radius = config.vehicle.radius
    if planner.transition_candidates <= 0:
        return None
    t = flight.time
    until = t + (planner.transition_preview_time if look is None else look)
    hp = flight.hold_point()

    def score(xy, beat=None):
        # With ``beat`` [m], the flight stops once its samples come closer than
        # that (their least clearance bounds the flight's score from above, the
        # densified path's being no larger): it can no longer win, and its
        # score, below ``beat``, decides as the whole flight's would.
        bound = None if beat is None else \
            (lambda t, x: sample_score(world, preds, t, x, radius, planner.mover_margin,
                                       planner.mover_time_tolerance) < beat)
        tt, xx = flight.preview(until, hold_xy=xy, stop=bound)
        fc = check_flight(world, preds or (), tt, xx, radius, planner.mover_margin,
                          planner.mover_time_tolerance, planner.check_interval)
        return min(fc.static_m, fc.moving_m)

    s0 = score(hp)
    if s0 >= planner.transition_search_clearance:
        return None
    best, best_s, flown = hp, s0, 1
    for c in transition_candidates(hp, world, radius, planner.transition_shift,
                                   planner.transition_candidates)[1:]:
        s = score(c, beat=best_s)
        flown += 1
        if s > best_s:
            best, best_s = c, s
        if best_s >= planner.transition_search_clearance:
            break
    rec = {"time": round(float(t), 3), "from": [round(float(v), 3) for v in hp],
           "to": [round(float(v), 3) for v in best], "score_m": round(float(best_s), 4),
           "kept_score_m": round(float(s0), 4), "flown": flown}
    if best_s > s0 + 0.05:
        flight.move_hold(best)
    else:
        rec["to"] = rec["from"]
    return rec
