"""Primitives on *columns*: a law's quantity is a Python ``float`` (one
vehicle, the ordinary diagram's hot loop) or a numpy array of shape (N,)
(a batch of N vehicles, :mod:`rotorloss_drake.batch`).

The control laws are written once on these, so the single and the batched
diagrams run the same source.  On floats every primitive is the plain
Python or ``math`` operation the laws used before (same results, bit for
bit); on arrays it is numpy's elementwise counterpart.  ``select`` takes
both branches already computed, so a branch may only hold expressions that
are finite on every column (divisions guard their denominator).
"""

import math

import numpy as np


def is_column(x) -> bool:
    """True for an array of a batch, False for a plain number."""
    return isinstance(x, np.ndarray)


def select(cond, a, b):
    """``a if cond else b``, per column."""
    if not isinstance(cond, np.ndarray):
        return a if cond else b
    return np.where(cond, a, b)


def both(a, b):
    """``a and b`` on conditions, per column."""
    if not (isinstance(a, np.ndarray) or isinstance(b, np.ndarray)):
        return bool(a and b)
    return np.logical_and(a, b)


def neither(a, b):
    """``not (a or b)`` on conditions, per column."""
    if not (isinstance(a, np.ndarray) or isinstance(b, np.ndarray)):
        return not (a or b)
    return np.logical_not(np.logical_or(a, b))


def negate(a):
    """``not a`` on a condition, per column."""
    if not isinstance(a, np.ndarray):
        return not a
    return np.logical_not(a)


def zero(like):
    """0.0, or a column of zeros shaped like ``like``."""
    return np.zeros_like(like) if is_column(like) else 0.0


def hypot(a, b):
    if is_column(a) or is_column(b):
        return np.hypot(a, b)
    return math.hypot(a, b)


def sqrt(a):
    if is_column(a):
        return np.sqrt(a)
    return math.sqrt(a)


def atan2(a, b):
    if is_column(a) or is_column(b):
        return np.arctan2(a, b)
    return math.atan2(a, b)


def sin(a):
    return np.sin(a) if is_column(a) else math.sin(a)


def cos(a):
    return np.cos(a) if is_column(a) else math.cos(a)


def clamp(v, lo: float, hi: float):
    """``max(lo, min(hi, v))``, per column."""
    if is_column(v):
        return np.maximum(lo, np.minimum(hi, v))
    return max(lo, min(hi, v))


def clip2(ax, ay, limit: float):
    """(ax, ay) scaled to length ``limit`` where longer, and whether it was."""
    a = hypot(ax, ay)
    over = a > limit
    d = select(over, a, 1.0)
    return select(over, ax * limit / d, ax), select(over, ay * limit / d, ay), over


def scale(vector, s):
    """A constant vector (k,) times a column: (k,) for a float, (k, N) for an array."""
    v = np.asarray(vector, dtype=float)
    if is_column(s):
        return v[:, None] * s
    return v * s
