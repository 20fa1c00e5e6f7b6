"""Moving obstacles: their motion, what the vehicle senses of them, and
their predicted sweep (pure numpy, no pydrake).

A mover is a ceiling-high cylinder of ``radius`` [m] whose axis moves at
constant ``speed`` [m/s] along the closed polyline through its
``waypoints`` ([x, y] in the world frame W [m]), starting at
``waypoints[0]`` at t = 0 and looping (the last waypoint joins the first).
One waypoint (or speed 0) means it stands still.  A **moving box** (a
forklift: ``size`` [sx, sy] [m] instead of a radius) is a ceiling-high box
whose long side ``sx`` points along the segment it drives on; it strikes
as that box (:meth:`Mover.clearance`).  In range, the vehicle sees the box
and its heading and predicts the box itself sliding on at its velocity
(:class:`Prediction` ``half``, ``axis``); out of range (remembered), it may
have turned, and it is predicted as the disc that holds it in every
heading (``radius`` = half its diagonal), grown as below.

The vehicle knows a mover only while the mover's surface is within the
world's ``sensing_range`` [m] of the vehicle's centre, and then with its
current position and velocity.  The prediction is **constant velocity from
the sensing instant** (:class:`Prediction`): the vehicle does not know the
polyline.  It is refreshed at every sensing check, so a mover that turns
at a corner is re-predicted within one check interval.

With ``planner.mover_reversal`` a mover in range may also **reverse** at
any instant (a shuttle at the end of its run; the vehicle does not know
where that is): ``s`` seconds after the sensing it is anywhere on its line
of travel within ``s x speed`` of where it was seen, ahead or behind
(:meth:`Prediction.behind`), a set that grows along the line only; behind, it
grows for at most ``planner.mover_reversal_horizon`` s (a reversal is seen at
the next check and predicted from there).

With ``planner.mover_turns`` the vehicle also **remembers where it has
seen a mover turn back**: two sightings one check apart with opposite
velocities place the turning point on the mover's line (:func:`turn_point`).
A mover in range heading for a turning point seen on its line (within
:data:`TURN_LATERAL` of it) is predicted to turn there and come back, and
to turn again at a turning point seen behind it (a shuttle bouncing between
the ends it was seen at; :attr:`Prediction.ends`).  Ends not yet seen are
not predicted: there the prediction is constant velocity, as without.

A mover that has left the range is **remembered** (:func:`remembered`): its
last prediction is kept until its horizon ends, widened by what the vehicle
cannot know - the mover may have turned.  Its radius grows by ``growth``
[m/s] per second since it was last seen (``planner.mover_unseen_growth`` x
its last-seen speed; twice that speed contains every path at that speed),
and where the vehicle is now, the mover is known to be absent: it was not
within the sensing range at the check, so it cannot reach a point sooner
than its speed allows (:func:`predicted_clearance` takes the larger of the
two bounds).
"""

import dataclasses as dc
import math
from typing import Dict, List, Optional, Sequence

import numpy as np

from ..geometry import rectangle_distance


@dc.dataclass
class Mover:
    """One moving obstacle (see the module docstring)."""

    radius: float  # [m] (a box: half its diagonal, the disc it is predicted as)
    speed: float  # [m/s]
    waypoints: np.ndarray  # (K, 2) [m]
    size: Optional[np.ndarray] = None  # a moving box's full sides [sx, sy] [m]

    def __post_init__(self):
        self.waypoints = np.asarray(self.waypoints, float).reshape(-1, 2)
        if self.size is not None:
            self.size = np.asarray(self.size, float).reshape(2)
            self.radius = float(0.5 * np.hypot(*self.size))
        closed = np.vstack([self.waypoints, self.waypoints[:1]])
        self._seg = np.diff(closed, axis=0)  # (K, 2) segment vectors
        self._len = np.hypot(self._seg[:, 0], self._seg[:, 1])  # (K,)
        self._cum = np.concatenate([[0.0], np.cumsum(self._len)])  # (K+1,)
        self.perimeter = float(self._cum[-1])

    @property
    def still(self) -> bool:
        return self.speed == 0.0 or self.perimeter <= 1e-12

    def _locate(self, t):
        """Segment index (M,) and arc length into it [m] at times ``t`` (M,)."""
        t = np.atleast_1d(np.asarray(t, float))
        s = np.mod(self.speed * t, self.perimeter)
        k = np.searchsorted(self._cum, s, side="right") - 1
        k = np.clip(k, 0, len(self._len) - 1)
        # Zero-length segments (repeated waypoints) are skipped by searchsorted.
        return k, s - self._cum[k]

    def position(self, t) -> np.ndarray:
        """Axis position [x, y] [m] at time(s) ``t`` [s]: (2,) for a scalar, else (M, 2)."""
        scalar = np.ndim(t) == 0
        t = np.atleast_1d(np.asarray(t, float))
        if self.still:
            out = np.repeat(self.waypoints[:1], len(t), axis=0)
        else:
            k, u = self._locate(t)
            f = np.where(self._len[k] > 0, u / np.maximum(self._len[k], 1e-300), 0.0)
            out = self.waypoints[k] + f[:, None] * self._seg[k]
        return out[0] if scalar else out

    def velocity(self, t) -> np.ndarray:
        """Axis velocity [m/s] in W at time(s) ``t`` [s] (the segment's direction x speed)."""
        scalar = np.ndim(t) == 0
        t = np.atleast_1d(np.asarray(t, float))
        if self.still:
            out = np.zeros((len(t), 2))
        else:
            k, _ = self._locate(t)
            out = self.speed * self._seg[k] / np.maximum(self._len[k], 1e-300)[:, None]
        return out[0] if scalar else out

    def last_turn(self, t: float, min_deg: float = 1.0):
        """(time [s], angle [deg]) of the last turn at or before ``t`` [s]:
        the last waypoint it passed where its direction changed by more
        than ``min_deg`` (180 where a shuttle reverses at the end of its
        run), or (None, None) if it has not turned since t = 0 (it starts
        at ``waypoints[0]``, which is no turn) or stands still."""
        if self.still:
            return None, None
        k, u = self._locate(float(t))
        k, t_pass = int(k[0]), float(t) - float(u[0]) / self.speed
        b = self._seg[k]  # the direction out of waypoint k (never a zero-length segment)
        n = len(self._len)
        for _ in range(n):
            if t_pass <= 1e-12:
                return None, None
            a = self._seg[k - 1]  # into waypoint k
            if np.hypot(*a) > 0:  # a repeated waypoint is no turn: look past it
                deg = _turn_deg(a, b)
                if deg > min_deg:
                    return t_pass, deg
                b = a
            k = (k - 1) % n
            t_pass -= self._len[k] / self.speed
        return None, None

    def turns_per_loop(self, min_deg: float = 1.0) -> int:
        """How many of its waypoints turn it by more than ``min_deg`` per loop
        (a shuttle between two ends: 2; standing still: 0)."""
        if self.still:
            return 0
        segs = [s for s, n in zip(self._seg, self._len) if n > 0]
        return sum(_turn_deg(segs[k - 1], segs[k]) > min_deg for k in range(len(segs)))

    def heading(self, t) -> np.ndarray:
        """Direction of travel [rad] at times ``t`` (M,) [s] (the first
        segment's while it stands still)."""
        t = np.atleast_1d(np.asarray(t, float))
        if self.still:
            d = self._seg[0] if len(self._seg) and self._len[0] > 0 else np.array([1.0, 0.0])
            return np.full(len(t), math.atan2(d[1], d[0]))
        k, _ = self._locate(t)
        return np.arctan2(self._seg[k, 1], self._seg[k, 0])

    def clearance(self, t, xy, radius: float) -> np.ndarray:
        """Clearance [m] of a hull of ``radius`` at ``xy`` (N, 2) at times
        ``t`` (N,) [s] from this mover where it really is: its disc, or its
        box turned along its segment."""
        t = np.asarray(t, float).reshape(-1)
        xy = np.atleast_2d(np.asarray(xy, float))
        p = self.position(t)
        if self.size is None:
            return np.hypot(*(xy - p).T) - self.radius - radius
        a = self.heading(t)
        d = xy - p
        u = np.cos(a) * d[:, 0] + np.sin(a) * d[:, 1]  # along the long side
        v = -np.sin(a) * d[:, 0] + np.cos(a) * d[:, 1]
        return rectangle_distance(u, v, 0.5 * self.size[0], 0.5 * self.size[1]) - radius


def _turn_deg(a, b) -> float:
    """The angle [deg] between two non-zero direction vectors (2,)."""
    c = float(np.dot(a, b) / (np.hypot(*a) * np.hypot(*b)))
    return math.degrees(math.acos(min(1.0, max(-1.0, c))))


def movers_of(defs: Sequence[dict]) -> List[Mover]:
    """Movers from checked world definitions (``{radius | size, speed, waypoints}``)."""
    return [Mover(float(d.get("radius", 0.0)), float(d["speed"]),
                  np.asarray(d["waypoints"], float),
                  None if d.get("size") is None else np.asarray(d["size"], float))
            for d in defs]


# A turning point seen counts for a mover's line when it lies within this
# distance of the line [m], and two turning points closer than this are one [m].
TURN_LATERAL = 0.5
TURN_MERGE = 0.5


def turn_point(prev: "Prediction", now: "Prediction") -> Optional[np.ndarray]:
    """Where a mover turned back between two sightings ``prev`` and ``now``
    (of one mover, in range both times) [m], or None if its velocity did not
    reverse (cosine below -0.9) or it is still.  At its constant speed it
    went on along ``prev``'s heading, turned, and came back to where ``now``
    saw it."""
    sp, sn = float(np.hypot(*prev.v)), float(np.hypot(*now.v))
    if sp <= 1e-9 or sn <= 1e-9 or float(prev.v @ now.v) > -0.9 * sp * sn:
        return None
    d = prev.v / sp
    travel = sp * max(now.t - prev.t, 0.0)
    u = float((now.p - prev.p) @ d)
    return prev.p + d * max(0.5 * (travel + u), 0.0)


def _bounce(s, lo, hi):
    """Arc length (M,) along the line at travel ``s`` (M,) [m] of a point
    starting at 0 heading +, turning back at ``hi`` > 0 and at ``lo`` < 0
    (either may be infinite: no turn there)."""
    s = np.asarray(s, float)
    if not math.isfinite(hi):
        return s.copy()
    if not math.isfinite(lo):
        return np.where(s <= hi, s, 2.0 * hi - s)
    L = hi - lo
    x = np.mod(s - lo, 2.0 * L)
    return lo + np.where(x <= L, x, 2.0 * L - x)


def _bounce_span(s0, s1, lo, hi):
    """The least and greatest arc length (M,) each over travels [s0, s1]
    (M,) [m] of :func:`_bounce`."""
    u0, u1 = _bounce(s0, lo, hi), _bounce(s1, lo, hi)
    a, b = np.minimum(u0, u1), np.maximum(u0, u1)
    if not math.isfinite(hi):
        return a, b
    if not math.isfinite(lo):
        peak = (s0 <= hi) & (s1 >= hi)
        return a, np.where(peak, hi, b)
    L = hi - lo
    # Turns at hi at travels hi + 2kL, at lo at hi + (2k + 1)L (k >= 0).
    k = np.maximum(np.ceil((s0 - hi) / (2.0 * L)), 0.0)
    peak = hi + 2.0 * k * L <= s1
    k = np.maximum(np.ceil((s0 - hi - L) / (2.0 * L)), 0.0)
    trough = hi + (2.0 * k + 1.0) * L <= s1
    return np.where(trough, lo, a), np.where(peak, hi, b)


@dc.dataclass
class Prediction:
    """A sensed mover: position ``p`` [m] and velocity ``v`` [m/s] at the
    sensing time ``t`` [s]; predicted at constant velocity for at most
    ``horizon`` s after ``t`` (later it is not predicted at all)."""

    index: int  # which mover
    t: float
    p: np.ndarray  # (2,)
    v: np.ndarray  # (2,)
    radius: float
    horizon: float
    # A remembered mover (out of range; see the module docstring): radius
    # growth [m/s] after t, and the check that did not see it - the
    # vehicle's centre [m], time [s] and sensing range [m].
    growth: float = 0.0
    unseen_xy: Optional[np.ndarray] = None
    unseen_t: float = 0.0
    unseen_range: float = 0.0
    # A moving box seen in range: half its sides [m] (along ``axis``,
    # across) and the unit direction of its long side in W at ``t``.
    half: Optional[np.ndarray] = None
    axis: Optional[np.ndarray] = None
    # It may reverse at any instant (planner.mover_reversal): s seconds
    # after ``t`` it is anywhere between p - min(s, reversal_horizon) v and
    # p + s v.
    reversal: bool = False
    reversal_horizon: float = math.inf  # [s]
    # Turning points seen (planner.mover_turns): arc lengths [m] along its
    # heading from p at which it turns back, behind (< 0) and ahead (> 0);
    # None, or an infinite one: no turn known there.
    ends: Optional[tuple] = None

    @property
    def seen(self) -> bool:
        """Is the mover in range at the check that made this prediction?"""
        return self.unseen_xy is None

    def _line(self):
        """(unit heading (2,), speed [m/s])."""
        sp = float(np.hypot(*self.v))
        return (self.v / sp if sp > 0 else np.array([1.0, 0.0])), sp

    def at(self, t) -> np.ndarray:
        """Predicted axis position(s) (M, 2) at times ``t`` (M,) [s] (turned
        back at the :attr:`ends` seen)."""
        t = np.atleast_1d(np.asarray(t, float))
        if self.ends is not None:
            d, sp = self._line()
            u = _bounce(sp * (t - self.t), *self.ends)
            return self.p[None, :] + u[:, None] * d[None, :]
        return self.p[None, :] + (t - self.t)[:, None] * self.v[None, :]

    def span(self, lo, hi):
        """Where it may be between times ``lo`` and ``hi`` (M,) [s]: the
        ends (M, 2) each of the stretch of its line it covers (constant
        velocity; with ``reversal``, as far behind as :meth:`behind`; with
        :attr:`ends`, turned back there)."""
        if self.reversal:
            return self.behind(hi), self.at(hi)
        if self.ends is not None:
            d, sp = self._line()
            a, b = _bounce_span(sp * (np.asarray(lo, float) - self.t),
                                sp * (np.asarray(hi, float) - self.t), *self.ends)
            return self.p[None, :] + a[:, None] * d[None, :], \
                self.p[None, :] + b[:, None] * d[None, :]
        return self.at(lo), self.at(hi)

    def radius_at(self, t) -> np.ndarray:
        """Predicted radius [m] at times ``t`` (M,) [s] (grown if remembered)."""
        t = np.atleast_1d(np.asarray(t, float))
        return self.radius + self.growth * np.maximum(t - self.t, 0.0)

    def behind(self, t) -> np.ndarray:
        """The other end of where it may be at times ``t`` (M,) [s]: the
        constant-velocity point itself, or with ``reversal`` the point as far
        behind the sensed position (M, 2)."""
        if not self.reversal:
            return self.at(t)
        t = np.atleast_1d(np.asarray(t, float))
        s = np.clip(t - self.t, 0.0, self.reversal_horizon)
        return self.p[None, :] - s[:, None] * self.v[None, :]

    def sweep(self):
        """The capsule it sweeps over the horizon: (start (2,), end (2,), radius [m])."""
        if self.ends is not None and not self.reversal:
            a, b = self.span(np.array([self.t]), np.array([self.t + self.horizon]))
            return a[0], b[0], self.radius
        start = (self.p - min(self.horizon, self.reversal_horizon) * self.v if self.reversal
                 else self.p.copy())
        return start, self.p + self.horizon * self.v, self.radius


def reversing(preds: Sequence[Prediction], horizon: float) -> List[Prediction]:
    """``preds`` with each mover in range that is predicted at constant
    velocity made one that may reverse within ``horizon`` [s]
    (:attr:`Prediction.reversal`, ``reversal_horizon``; its turning points
    seen, if any, dropped: the reversal covers them); remembered movers and
    predictions that reverse already are kept as they are."""
    return [dc.replace(p, reversal=True, reversal_horizon=float(horizon), ends=None)
            if p.seen and not p.reversal else p for p in preds]


def line_ends(p, v, points) -> Optional[tuple]:
    """(behind, ahead) arc lengths [m] along the heading of ``v`` from ``p``
    of the nearest turning points among ``points`` (K, 2) [m] that lie
    within :data:`TURN_LATERAL` of the line (-inf / inf: none there), or
    None if there is none or the mover is still."""
    sp = float(np.hypot(*v))
    pts = np.asarray(points, float).reshape(-1, 2)
    if sp <= 1e-9 or len(pts) == 0:
        return None
    d = np.asarray(v, float) / sp
    r = pts - np.asarray(p, float)[None, :]
    u, w = r @ d, np.abs(r @ np.array([-d[1], d[0]]))
    on = w <= TURN_LATERAL
    ahead = u[on & (u > 1e-6)]
    behind = u[on & (u < -1e-6)]
    ends = (float(np.max(behind)) if len(behind) else -math.inf,
            float(np.min(ahead)) if len(ahead) else math.inf)
    return None if ends == (-math.inf, math.inf) else ends


def sense(movers: Sequence[Mover], xy, t: float, sensing_range: float,
          horizon: float, reversal: bool = False,
          reversal_horizon: float = math.inf, turns=None) -> List[Prediction]:
    """The movers known at time ``t`` [s] to a vehicle at ``xy`` [m]: those whose
    surface is within ``sensing_range`` [m] of it, with their current state
    (``reversal``: each may reverse, :attr:`Prediction.reversal`, for at most
    ``reversal_horizon`` s ahead; ``turns``: mover index -> the turning points
    seen (K, 2) [m], :attr:`Prediction.ends`)."""
    out = []
    for i, m in enumerate(movers):
        p = m.position(t)
        if math.hypot(p[0] - xy[0], p[1] - xy[1]) - m.radius <= sensing_range:
            half = axis = None
            if m.size is not None:
                a = float(m.heading(t)[0])
                half, axis = 0.5 * m.size, np.array([math.cos(a), math.sin(a)])
            v = m.velocity(t)
            ends = line_ends(p, v, turns[i]) if turns and i in turns else None
            out.append(Prediction(i, float(t), p, v, m.radius, float(horizon),
                                  half=half, axis=axis, reversal=bool(reversal),
                                  reversal_horizon=float(reversal_horizon), ends=ends))
    return out


def remembered(memory: Dict[int, Prediction], seen: Sequence[Prediction], xy, t: float,
               sensing_range: float, growth_factor: float) -> List[Prediction]:
    """Update ``memory`` (mover index -> its last in-range prediction) with
    the movers ``seen`` at time ``t`` [s] by a vehicle at ``xy`` [m], and
    return the remembered predictions of those out of range whose horizon
    has not ended: radius growing at ``growth_factor`` x the last-seen speed
    [m/s], and absent from the sensing range at this check (module
    docstring).  ``growth_factor`` 0 keeps the unwidened last prediction."""
    for p in seen:
        memory[p.index] = p
    now = {p.index for p in seen}
    out = []
    for i, p in sorted(memory.items()):
        if i in now or t > p.t + p.horizon:
            continue
        out.append(dc.replace(p, growth=float(growth_factor) * float(np.hypot(*p.v)),
                              unseen_xy=np.asarray(xy, float)[:2].copy(), unseen_t=float(t),
                              unseen_range=float(sensing_range)))
    return out


def _point_segment_distance(q, a, b):
    """Distance from points q (N, 2) to the segments a-b (N, 2 each) [m]."""
    ab = b - a
    L2 = np.sum(ab * ab, axis=1)
    f = np.where(L2 > 0, np.sum((q - a) * ab, axis=1) / np.maximum(L2, 1e-300), 0.0)
    f = np.clip(f, 0.0, 1.0)
    return np.hypot(*(q - (a + f[:, None] * ab)).T)


def _swept_box_distance(q, a, b, half, axis):
    """Signed distance [m] from points q (N, 2) to a box of half sides
    ``half`` (along ``axis``, across) whose centre slides from a to b (N, 2
    each): the distance to the rectangle that holds the sweep (exact when
    the slide is along ``axis``, as a moving box's is)."""
    perp = np.array([-axis[1], axis[0]])
    c, s = 0.5 * (a + b), b - a
    d = q - c
    return rectangle_distance(d @ axis, d @ perp, half[0] + 0.5 * np.abs(s @ axis),
                              half[1] + 0.5 * np.abs(s @ perp))


def predicted_clearance(preds: Sequence[Prediction], t, xy, radius: float,
                        time_tolerance: float = 0.0) -> np.ndarray:
    """Clearance [m] of a hull of ``radius`` at positions ``xy`` (N, 2) and
    times ``t`` (N,) [s] to the predicted movers: per point, the least
    distance to where a mover is predicted within ``time_tolerance`` s of
    that time, less the radii.  Points beyond a prediction's horizon (or
    before its sensing time less the tolerance) do not see it (+inf).  A
    moving box in range is its box sliding on (see the module doc).  A
    remembered mover's radius is its grown one at the window's end, and
    the clearance is at least what its absence from the sensing range at
    the check allows: range - speed x (time since the check) - distance
    from the vehicle's centre then - hull radius."""
    xy = np.atleast_2d(np.asarray(xy, float))
    t = np.atleast_1d(np.asarray(t, float))
    out = np.full(len(t), np.inf)
    for p in preds:
        lo = np.maximum(t - time_tolerance, p.t)
        hi = np.minimum(t + time_tolerance, p.t + p.horizon)
        ok = hi >= lo
        if not np.any(ok):
            continue
        # Where it may be in the window (Prediction.span): from its
        # constant-velocity point at lo to the one at hi; with reversal,
        # anywhere on its line within speed x (hi - t_sensed) behind or ahead;
        # with the turning points seen, turned back there.
        a, b = p.span(lo[ok], hi[ok])
        if p.half is not None and p.seen:  # a moving box in range: the box itself
            d = _swept_box_distance(xy[ok], a, b, p.half, p.axis)
        else:
            d = _point_segment_distance(xy[ok], a, b) - p.radius_at(hi[ok])
        if not p.seen:
            reach = float(np.hypot(*p.v)) * np.maximum(hi[ok] - p.unseen_t, 0.0)
            d = np.maximum(d, p.unseen_range - reach
                           - np.hypot(*(xy[ok] - p.unseen_xy[None, :]).T))
        out[ok] = np.minimum(out[ok], d - radius)
    return out


def true_clearance(movers: Sequence[Mover], t, xy, radius: float) -> np.ndarray:
    """Clearance [m] of a hull of ``radius`` at ``xy`` (N, 2) and times ``t``
    (N,) [s] to the movers where they really are (inf without movers)."""
    xy = np.atleast_2d(np.asarray(xy, float))
    out = np.full(len(xy), np.inf)
    for m in movers:
        out = np.minimum(out, m.clearance(t, xy, radius))
    return out


def swept_clearance(preds: Sequence[Prediction], xy, radius: float) -> np.ndarray:
    """Clearance [m] of ``xy`` (N, 2) to the capsules the in-range
    predictions sweep over their horizon, regardless of time (what a tree
    repair prunes).  Remembered movers are left out: the capsule of their
    grown radius would prune most of the tree, and the replanned path is
    checked against them in time (:func:`predicted_clearance`)."""
    xy = np.atleast_2d(np.asarray(xy, float))
    out = np.full(len(xy), np.inf)
    for p in preds:
        if not p.seen:
            continue
        a, b, r = p.sweep()
        d = _point_segment_distance(xy, np.repeat(a[None], len(xy), 0),
                                    np.repeat(b[None], len(xy), 0))
        out = np.minimum(out, d - r - radius)
    return out


def lane_clearance(preds: Sequence[Prediction], xy, radius: float) -> np.ndarray:
    """Clearance [m] of a hull of ``radius`` at ``xy`` (N, 2) from the
    *lanes* of the predictions, regardless of time: the whole line through
    where each mover was seen, along its velocity (a shuttle comes back
    along it, from ends the vehicle does not know), less the mover's
    half-width across it (its radius; a box's half side across).  A mover
    standing still is its disc.  ``inf`` without predictions."""
    xy = np.atleast_2d(np.asarray(xy, float))
    out = np.full(len(xy), np.inf)
    for p in preds:
        d = xy - p.p[None, :]
        sp = float(np.hypot(*p.v))
        across = float(p.half[1]) if p.half is not None else p.radius
        if sp > 1e-9:
            u = p.v / sp
            dist = np.abs(d[:, 0] * u[1] - d[:, 1] * u[0])
        else:
            dist = np.hypot(d[:, 0], d[:, 1])
        out = np.minimum(out, dist - across - radius)
    return out


def random_movers(world, n: int, speed_range, rng: np.random.Generator, radius: float = 0.4,
                  keep_clear: float = 1.0, half_length=(2.0, 4.0)) -> List[dict]:
    """``n`` shuttles crossing the world's start-goal line: each runs between
    two points ``2 x half_length`` [m] apart through a point of the line
    (a uniform fraction 0.2-0.8 of the way), at a uniform heading and a
    speed uniform in ``speed_range`` [m/s], starting at a uniform point of
    its loop.  Rejection-sampled (up to 1000 tries each) so that the path
    keeps ``radius + keep_clear`` [m] from the start and the goal and stays
    in the bounds (0.5 m in); seeded by ``rng`` only."""
    b = world.bounds
    s, g = np.asarray(world.start, float), np.asarray(world.goal, float)
    out = []
    for _ in range(int(n)):
        for _try in range(1000):
            c = s + rng.uniform(0.2, 0.8) * (g - s)
            a = rng.uniform(0.0, math.pi)
            h = rng.uniform(*half_length)
            d = h * np.array([math.cos(a), math.sin(a)])
            p0, p1 = c - d, c + d
            lo = np.array([b[0] + 0.5, b[2] + 0.5])
            hi = np.array([b[1] - 0.5, b[3] - 0.5])
            p0, p1 = np.clip(p0, lo, hi), np.clip(p1, lo, hi)
            q = np.vstack([s, g])
            dist = _point_segment_distance(q, np.repeat(p0[None], 2, 0), np.repeat(p1[None], 2, 0))
            if np.linalg.norm(p1 - p0) > 1.0 and np.all(dist >= radius + keep_clear):
                break
        v = float(rng.uniform(*speed_range)) if len(speed_range) == 2 else float(speed_range[0])
        # Start anywhere on the loop: the first waypoint is that point.
        f = rng.uniform(0.0, 2.0)
        start = p0 + f * (p1 - p0) if f <= 1 else p1 + (f - 1) * (p0 - p1)
        wps = [start, p1, p0] if f <= 1 else [start, p0, p1]
        out.append({"radius": float(radius), "speed": round(v, 3),
                    "waypoints": [[round(float(x), 3) for x in p] for p in wps]})
    return out
