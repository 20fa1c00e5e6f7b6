"""Primitives on *columns*: a law's quantity is a Python ``float`` (one
vehicle, the ordinary diagram's hot loop) or a numpy array of shape (N,)
(a batch of N vehicles, :mod:`rotorloss_drake.batch`).

The control laws are written once on these, so the single and the batched
diagrams run the same source.  On floats every primitive is the plain
Python or ``math`` operation the laws used before (same results, bit for
bit); on arrays it is numpy's elementwise counterpart.  ``select`` takes
both branches already computed, so a branch may only hold expressions that
are finite on every column (divisions guard their denominator).

Each primitive tests ``type(x) is ndarray`` once (the cheapest test: the
float path runs at every controller sample) and otherwise calls its float
branch, a named function of :data:`FLOAT`: the branch that numba compiles
when the laws run compiled (:mod:`.compiled_chain`), so that the float path
is written once.
"""

import math

import numpy as np

_ARRAY = np.ndarray


# The float branches (one vehicle), one named function per primitive.

def _select(cond, a, b):
    return a if cond else b


def _both(a, b):
    return bool(a and b)


def _neither(a, b):
    return not (a or b)


def _negate(a):
    return not a


def _outside(v, lo, hi):
    return 1.0 if (v < lo or v > hi) else 0.0


def _root_clamped(v, lo, hi, k):
    return math.sqrt(min(max(v, lo), hi) / k)


def _zero(like):
    return 0.0


def _hypot(a, b):
    return math.hypot(a, b)


def _sqrt(a):
    return math.sqrt(a)


def _atan2(a, b):
    return math.atan2(a, b)


def _sin(a):
    return math.sin(a)


def _cos(a):
    return math.cos(a)


def _clamp(v, lo, hi):
    return max(lo, min(hi, v))


def _clip2(ax, ay, limit):
    a = math.hypot(ax, ay)
    if a > limit:
        return ax * limit / a, ay * limit / a, True
    return ax, ay, False


def _shorten(ax, ay, a, limit):
    return (ax * limit / a, ay * limit / a) if a > limit else (ax, ay)


def _scale(vector, s):
    return vector * s


def _matvec(M, v):
    return M @ v


# The primitives: arrays of N vehicles here, floats by the branches above.

def select(cond, a, b):
    """``a if cond else b``, per column."""
    if type(cond) is _ARRAY:
        return np.where(cond, a, b)
    return _select(cond, a, b)


def both(a, b):
    """``a and b`` on conditions, per column."""
    if type(a) is _ARRAY or type(b) is _ARRAY:
        return np.logical_and(a, b)
    return _both(a, b)


def neither(a, b):
    """``not (a or b)`` on conditions, per column."""
    if type(a) is _ARRAY or type(b) is _ARRAY:
        return np.logical_not(np.logical_or(a, b))
    return _neither(a, b)


def negate(a):
    """``not a`` on a condition, per column."""
    if type(a) is _ARRAY:
        return np.logical_not(a)
    return _negate(a)


def outside(v, lo: float, hi: float):
    """1.0 where ``v`` is below ``lo`` or above ``hi``, else 0.0, per column."""
    if type(v) is _ARRAY:
        return ((v < lo) | (v > hi)).astype(float)
    return _outside(v, lo, hi)


def root_clamped(v, lo: float, hi: float, k: float):
    """sqrt(min(max(v, lo), hi) / k), per column."""
    if type(v) is _ARRAY:
        return np.sqrt(np.maximum(lo, np.minimum(hi, v)) / k)
    return _root_clamped(v, lo, hi, k)


def zero(like):
    """0.0, or a column of zeros shaped like ``like``."""
    return np.zeros_like(like) if type(like) is _ARRAY else _zero(like)


def hypot(a, b):
    if type(a) is _ARRAY or type(b) is _ARRAY:
        return np.hypot(a, b)
    return _hypot(a, b)


def sqrt(a):
    return np.sqrt(a) if type(a) is _ARRAY else _sqrt(a)


def atan2(a, b):
    if type(a) is _ARRAY or type(b) is _ARRAY:
        return np.arctan2(a, b)
    return _atan2(a, b)


def sin(a):
    return np.sin(a) if type(a) is _ARRAY else _sin(a)


def cos(a):
    return np.cos(a) if type(a) is _ARRAY else _cos(a)


def clamp(v, lo: float, hi: float):
    """``max(lo, min(hi, v))``, per column."""
    if type(v) is _ARRAY:
        return np.maximum(lo, np.minimum(hi, v))
    return _clamp(v, lo, hi)


def clip2(ax, ay, limit: float):
    """(ax, ay) scaled to length ``limit`` where longer, and whether it was."""
    if type(ax) is not _ARRAY and type(ay) is not _ARRAY:
        return _clip2(ax, ay, limit)
    a = np.hypot(ax, ay)
    return shorten(ax, ay, a, limit) + (a > limit,)


def shorten(ax, ay, a, limit: float):
    """(ax, ay), of length ``a``, scaled to length ``limit`` where longer."""
    if type(a) is not _ARRAY:
        return _shorten(ax, ay, a, limit)
    over = a > limit
    d = np.where(over, a, 1.0)
    return np.where(over, ax * limit / d, ax), np.where(over, ay * limit / d, ay)


def scale(vector, s):
    """A constant vector (k,) times a column: (k,) for a float, (k, N) for an
    array; a vector per column (k, N) times the column (k, N)."""
    if type(s) is _ARRAY:
        v = np.asarray(vector, dtype=float)
        return v * s if v.ndim == 2 else v[:, None] * s
    return _scale(vector, s)


def matvec(M, v):
    """``M @ v``: a matrix (m, k) times a vector (k,) or columns (k, N); a
    matrix per column (N, m, k) times the columns (k, N), column by column."""
    if M.ndim == 3:
        return np.einsum("jmk,kj->mj", M, v)
    return _matvec(M, v)


# Each primitive and its float branch (what numba compiles for it).
FLOAT = {select: _select, both: _both, neither: _neither, negate: _negate,
         outside: _outside, root_clamped: _root_clamped, zero: _zero, hypot: _hypot,
         sqrt: _sqrt, atan2: _atan2, sin: _sin, cos: _cos, clamp: _clamp, clip2: _clip2,
         shorten: _shorten, scale: _scale, matvec: _matvec}
