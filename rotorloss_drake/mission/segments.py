"""The flown segments of a mission, ``(label, t (N,) [s], x (17, N))``,
joined into one trajectory in time order."""

import numpy as np


def join_segments(segments):
    """(t (N,), x (17, N)) of all ``segments`` in time order (a stable sort:
    samples at equal times keep the segments' order)."""
    t = np.concatenate([s[1] for s in segments])
    x = np.concatenate([s[2] for s in segments], axis=1)
    order = np.argsort(t, kind="stable")
    return t[order], x[:, order]
