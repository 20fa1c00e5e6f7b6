"""What the mission's flight touched: the hull's first strike on a pillar,
wall or moving obstacle, judged where each really was at the time."""

import numpy as np

from ..planning.movers import true_clearance
from .segments import join_segments


def first_strike(world, segments, radius, interval):
    """(time [s], what) of the hull's first contact with a pillar, wall or
    moving obstacle (where it really is at that time) along the flown
    segments, or (None, None).  Ground contact is judged by the
    landing/crash logic, not here."""
    t, x = join_segments(segments)
    p = x[0:3].T
    air = p[:, 2] > radius
    walls = world.clearance(p, radius)
    pill = world.pillar_clearance(p, radius)
    bad = np.flatnonzero(air & (walls < 0))
    hit = (float(t[bad[0]]), "pillar" if pill[bad[0]] < 0 else "wall") if len(bad) else None
    if world.moving_obstacles:
        tm, c = moving_clearance(world, t, p, radius)
        ok = tm >= 0  # the dense samples' rows
        pz = np.interp(tm, t, p[:, 2])
        mb = np.flatnonzero((c < 0) & (pz > radius) & ok)
        if len(mb) and (hit is None or tm[mb[0]] < hit[0]):
            hit = (float(tm[mb[0]]), "moving_obstacle")
    return hit if hit is not None else (None, None)


def struck_mover(world, segments, t_hit: float, radius: float):
    """What the mover the hull struck at ``t_hit`` [s] had just done:
    {"mover": its index in the world, "turned_s_before": seconds from its
    last turn (:meth:`~rotorloss_drake.planning.movers.Mover.last_turn`) to
    the strike (None: it had not turned), "turn_deg": that turn's angle
    (180: a shuttle reversing at the end of its run)}, or None if no mover
    was struck then.  A mover predicted at constant velocity from its last
    sighting before a turn was predicted elsewhere: the strike's cause reads
    this (campaign rows ``strike_mover_turned_s``, ``strike_mover_turn_deg``)."""
    if t_hit is None or not world.moving_obstacles:
        return None
    t, x = join_segments(segments)
    t, i = np.unique(t, return_index=True)
    xy = np.array([[np.interp(t_hit, t, x[0, i]), np.interp(t_hit, t, x[1, i])]])
    c = [float(m.clearance(np.array([t_hit]), xy, radius)[0]) for m in world.movers]
    k = int(np.argmin(c))
    if c[k] >= 0:
        return None
    t_turn, deg = world.movers[k].last_turn(t_hit)
    return {"mover": k, "turned_s_before": None if t_turn is None else float(t_hit - t_turn),
            "turn_deg": deg}


def moving_clearance(world, t, p, radius, dt: float = 0.01):
    """Times (M,) [s] every ``dt`` over the flight (t (N,), p (N, 3)) and the
    hull's clearance to the movers where they really are then [m] (M,)."""
    t, i = np.unique(t, return_index=True)
    p = p[i]
    tm = np.union1d(np.arange(t[0], t[-1], dt), t)
    xy = np.column_stack([np.interp(tm, t, p[:, 0]), np.interp(tm, t, p[:, 1])])
    return tm, true_clearance(world.movers, tm, xy, radius)
