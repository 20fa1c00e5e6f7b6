"""Where a vehicle threatened by movers can hold: straight moves scored
against the movers' predictions (pure numpy, no pydrake).

The mission's guard (:mod:`.guard`) takes its evasion candidates from here,
in this order; its flown check (:mod:`.manoeuvres`, the closed loop flown
from the current state) decides among the first ``planner.flown_candidates``.
"""

import math
from typing import Sequence

import numpy as np

from ..planning.movers import Prediction, predicted_clearance


def approach_clearance(preds: Sequence[Prediction], xy, targets, t: float, speed: float,
                       look: float, radius: float, time_tolerance: float = 0.0,
                       n: int = 30) -> np.ndarray:
    """Least predicted clearance [m] of a hull of ``radius`` that leaves
    ``xy`` (2,) at time ``t`` [s] straight for each of ``targets`` (K, 2) at
    ``speed`` [m/s] and then holds there for ``look`` s (K,)."""
    xy = np.asarray(xy, float)
    targets = np.atleast_2d(np.asarray(targets, float))
    if not preds:
        return np.full(len(targets), np.inf)
    step = targets - xy[None, :]  # (K, 2)
    dist = np.hypot(step[:, 0], step[:, 1])
    tau = np.linspace(0.0, 1.0, n)[None, :] * (dist / speed + look)[:, None]  # (K, n)
    frac = np.minimum(speed * tau, dist[:, None]) / np.maximum(dist, 1e-12)[:, None]
    path = xy[None, None, :] + frac[:, :, None] * step[:, None, :]  # (K, n, 2)
    c = predicted_clearance(preds, (t + tau).reshape(-1), path.reshape(-1, 2),
                            radius, time_tolerance)
    return c.reshape(len(targets), n).min(axis=1)


def evasion_candidates(preds: Sequence[Prediction], xy, t: float, speed: float, look: float,
                       radius: float, time_tolerance: float, distance: float, static_free,
                       headings: int = 16, step: float = 0.5, prefer: float = 0.0):
    """Where a vehicle threatened by movers at ``xy`` (2,) at time ``t`` [s]
    might hold, best first.

    Candidates: ``xy`` itself and points every ``step`` m up to ``distance``
    [m] away on ``headings`` headings, kept only if ``static_free(a, b)``
    (the straight move a -> b clears the pillars and walls).  Each is scored
    by :func:`approach_clearance` (a straight move at ``speed``, then a hold
    of ``look`` s).  Order: those scoring at least ``prefer`` [m] (a buffer
    against prediction error), then the other non-negative ones, each group
    nearest first (equally near: most clearance first), then the rest by
    score.  Returns (targets (K, 2), scores (K,) [m])."""
    xy = np.asarray(xy, float)
    rings = np.arange(step, distance + 1e-9, step)
    a = 2.0 * math.pi * np.arange(headings) / headings
    pts = [xy[None, :]]
    for r in rings:
        pts.append(xy[None, :] + r * np.column_stack([np.cos(a), np.sin(a)]))
    cand = np.vstack(pts)
    keep = np.array([i == 0 or bool(static_free(xy, c)) for i, c in enumerate(cand)])
    cand = cand[keep]
    score = approach_clearance(preds, xy, cand, t, speed, look, radius, time_tolerance)
    d = np.round(np.hypot(*(cand - xy).T), 6)
    group = np.where(score >= prefer, 0, np.where(score >= 0, 1, 2))
    # Groups 0 and 1 nearest first; group 2 by score alone.
    order = np.lexsort((-score, np.where(group < 2, d, 0.0), group))
    return cand[order].copy(), score[order].copy()


def evasion_target(preds: Sequence[Prediction], xy, t: float, speed: float, look: float,
                   radius: float, time_tolerance: float, distance: float, static_free,
                   headings: int = 16, step: float = 0.5, prefer: float = 0.0):
    """The first of :func:`evasion_candidates`: the nearest candidate whose
    score is at least ``prefer`` [m], else the nearest with a non-negative
    score, else the best-scoring one (the vehicle stays if nothing is free).
    Returns (target (2,), its score [m])."""
    cand, score = evasion_candidates(preds, xy, t, speed, look, radius, time_tolerance,
                                     distance, static_free, headings, step, prefer)
    return cand[0].copy(), float(score[0])


def sector_order(candidates, xy, sectors: int) -> np.ndarray:
    """The order (indices) in which to fly ``candidates`` (K, 2) [m] around a
    vehicle at ``xy``: the first candidate of each heading sector (``sectors``
    equal sectors, from -pi / (2 sectors); a candidate at ``xy`` itself is a
    sector of its own) in the order the sectors first appear, then the second
    of each, and so on.  The first candidate stays first; ``sectors`` <= 1
    keeps the order."""
    cand = np.asarray(candidates, float).reshape(-1, 2)
    if sectors <= 1 or len(cand) <= 1:
        return np.arange(len(cand))
    d = cand - np.asarray(xy, float)[None, :]
    here = np.hypot(d[:, 0], d[:, 1]) <= 1e-9
    width = 2.0 * math.pi / sectors
    # Sector edges a quarter sector off the headings 0, width / 2, width, ...
    # (the candidates' own rings lie on those headings, none on an edge).
    a = np.mod(np.arctan2(d[:, 1], d[:, 0]) + 0.25 * width, 2.0 * math.pi)
    sector = np.where(here, -1, np.floor(a / width).astype(int) % sectors)
    rank = np.zeros(len(cand), int)
    seen = {}
    first = {}
    for i, s in enumerate(sector):
        rank[i] = seen.get(s, 0)
        seen[s] = rank[i] + 1
        first.setdefault(s, i)
    return np.lexsort((np.array([first[s] for s in sector]), rank))
