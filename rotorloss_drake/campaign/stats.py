"""Statistics of study rows, shared by every table and summary: the Wilson
score interval of a rate and its two printed forms."""

import math


def wilson(k: int, n: int, z: float = 1.96):
    """Wilson score interval (lo, hi) of k successes in n trials (z = 1.96: 95 %)."""
    if n == 0:
        return (0.0, 1.0)
    p = k / n
    d = 1 + z * z / n
    c = (p + z * z / (2 * n)) / d
    h = z * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n)) / d
    return (max(0.0, c - h), min(1.0, c + h))


def percent(v) -> str:
    """A fraction as a percentage with one decimal ('-' for None)."""
    return "-" if v is None else f"{100 * v:.1f} %"


def rate_with_interval(k: int, n: int) -> str:
    """'k/n = p % (lo-hi %)' with the Wilson 95 % interval ('–' for n = 0)."""
    if n == 0:
        return "–"
    lo, hi = wilson(k, n)
    return f"{k}/{n} = {100 * k / n:.1f} % ({100 * lo:.1f}–{100 * hi:.1f} %)"
