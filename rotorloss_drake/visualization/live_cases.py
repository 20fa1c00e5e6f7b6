"""Which lost-rotor sets the live view flies, how it names them, and where
its camera starts (:mod:`rotorloss_drake.visualization.live`)."""

from __future__ import annotations

import itertools
from typing import Optional

import numpy as np

from ..failure_cases import FailureCase

# The camera starts this far behind the start [m] (horizontally, on the side
# away from the field's centre) and this high above it: close enough that a
# rotor disc is tens of pixels wide, with the field behind the vehicle.
CAMERA_BACK, CAMERA_UP = 2.4, 1.1


def _all_sets():
    for n in range(4):
        yield from itertools.combinations((1, 2, 3, 4), n)


def refusal(failed) -> Optional[str]:
    """Why the live view does not fly the lost-rotor set ``failed``, or None if it does."""
    failed = tuple(sorted(set(failed)))
    if len(failed) == 4:
        return "all four rotors lost: nothing can fly"
    case = FailureCase(failed)
    if case.kind == "two_adjacent":
        return (f"rotors {case.label()} are adjacent: the live view does not fly two "
                "adjacent lost rotors (no recovery at its altitude; docs/control.md "
                "section 13)")
    return None


# Every lost-rotor set with a controller: none, each single rotor, both
# opposing pairs and the four triples (not two adjacent rotors, not all four).
CONTROLLABLE_CASES = tuple(c for c in _all_sets() if refusal(c) is None)


def camera_position(world, target) -> np.ndarray:
    """Where the live view's camera starts, looking at ``target`` (3,) [m]:
    :data:`CAMERA_BACK` behind it, away from the field's centre, and
    :data:`CAMERA_UP` above it."""
    b = world.bounds
    d = np.array([0.5 * (b[0] + b[1]) - target[0], 0.5 * (b[2] + b[3]) - target[1]])
    n = float(np.linalg.norm(d))
    d = d / n if n > 1e-9 else np.array([0.0, 1.0])
    return np.asarray(target, dtype=float) + np.array([-CAMERA_BACK * d[0],
                                                       -CAMERA_BACK * d[1], CAMERA_UP])


def case_text(failed) -> str:
    """"four rotors", "rotor 3 lost", "rotors 2,4 lost"."""
    failed = tuple(failed)
    if not failed:
        return "four rotors"
    return f"rotor{'s' if len(failed) > 1 else ''} {','.join(map(str, failed))} lost"
