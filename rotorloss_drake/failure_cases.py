"""Failure cases as data: which rotors are lost, and how the rest are used.

Rotors are numbered 1-4 counter-clockwise seen from above (VEHICLE.md), so
"the next rotor" of rotor i is ``i % 4 + 1``.  Every case is described
relative to the lost rotor(s), so that any rotor index works by relabelling,
never by a copy of the paper's case.

Reduced-attitude inputs (paper eqs. 17-18, 21-22, 25), written as
``f = M u + c T_des`` for the 4 rotor thrusts f [N]:

- one lost (rotor i; neighbours j = i+1, k = i-1; opposite o = i+2):
  ``u1 = f_k - f_j``, ``u2 = f_k + f_j``, ``f_o = T_des - u2``.
  For i = 4 this is the paper's ``u1 = f3 - f1``, ``u2 = f3 + f1``.
- two opposing lost (i, i+2; remaining a = i+1, b = i+3):
  ``u = f_a - f_b``, ``f_a + f_b = T_des``.  For {2, 4}: ``u = f3 - f1``.
- three lost (remaining j): ``u = f_j``; T_des cannot be imposed.
- none lost (nominal): ``u = (f2 - f4, f3 - f1, f1 + f3 - f2 - f4)``, sum = T_des.
- two adjacent lost: no reduced-attitude controller is defined here.
"""

import dataclasses as dc
from typing import Optional, Tuple

import numpy as np

from .failure import parse_rotor_set

KINDS = ("none", "one", "two_opposing", "two_adjacent", "three")


def lost_rotors(health) -> Tuple[int, ...]:
    """The rotor numbers whose health (4 values, a list is fastest) is <= 0."""
    a, b, c, d = health
    if a > 0.0 and b > 0.0 and c > 0.0 and d > 0.0:  # the common case, at every sample
        return ()
    return _LOST[(a <= 0.0) + 2 * (b <= 0.0) + 4 * (c <= 0.0) + 8 * (d <= 0.0)]


# The lost-rotor tuple of each pattern of lost rotors (bit i: rotor i + 1),
# looked up at every controller sample of a damaged flight.
_LOST = tuple(tuple(i + 1 for i in range(4) if k >> i & 1) for k in range(16))


def port_label(failed) -> str:
    """A lost-rotor set as a port/system name part: "nominal" or "lost_2_4"."""
    return "nominal" if not failed else "lost_" + "_".join(map(str, failed))


def _next(i: int, step: int = 1) -> int:
    return (i - 1 + step) % 4 + 1


@dc.dataclass(frozen=True)
class FailureCase:
    """A set of lost rotors and what follows from it."""

    failed: Tuple[int, ...]

    @staticmethod
    def of(failed) -> "FailureCase":
        """From an iterable of rotor numbers or a comma list ("2,4")."""
        return FailureCase(parse_rotor_set(failed))

    @staticmethod
    def from_health(health) -> "FailureCase":
        """The case of a health vector (4): rotors at health <= 0 are lost."""
        return FailureCase(lost_rotors(list(health)))

    @property
    def kind(self) -> str:
        n = len(self.failed)
        if n == 0:
            return "none"
        if n == 1:
            return "one"
        if n == 3:
            return "three"
        a, b = self.failed
        return "two_opposing" if (b - a) == 2 else "two_adjacent"

    @property
    def health(self) -> np.ndarray:
        h = np.ones(4)
        for r in self.failed:
            h[r - 1] = 0.0
        return h

    @property
    def active(self) -> Tuple[int, ...]:
        return tuple(r for r in (1, 2, 3, 4) if r not in self.failed)

    def speed_pattern(self, lam: Optional[float]) -> np.ndarray:
        """Relative rotor speeds of the equilibrium family (4,), scaled by Omega_ref.

        one lost: the two neighbours 1, the opposite rotor ``lam`` (paper:
        O1 = O3, O2 = lam O1 for rotor 4).  two adjacent lost: the rotor after
        the lost pair 1, the other ``lam``.  two opposing: both 1.  three: 1.
        """
        pat = np.zeros(4)
        kind = self.kind
        if kind == "none":
            pat[:] = 1.0
        elif kind == "one":
            i = self.failed[0]
            pat[_next(i, 1) - 1] = 1.0
            pat[_next(i, 3) - 1] = 1.0
            pat[_next(i, 2) - 1] = lam
        elif kind == "two_adjacent":
            a, b = self.failed
            last = b if _next(a) == b else a  # the second of the lost pair, cyclically
            pat[_next(last, 1) - 1] = 1.0
            pat[_next(last, 2) - 1] = lam
        else:
            for r in self.active:
                pat[r - 1] = 1.0
        return pat

    @property
    def needs_lambda(self) -> bool:
        return self.kind in ("one", "two_adjacent")

    def input_map(self):
        """(M, c, input names) with rotor thrusts ``f = M u + c T_des`` [N].

        Raises ValueError for a case with no reduced-attitude controller.
        """
        kind = self.kind
        M = np.zeros((4, 0))
        c = np.zeros(4)
        if kind == "one":
            i = self.failed[0]
            j, k, o = _next(i, 1) - 1, _next(i, 3) - 1, _next(i, 2) - 1
            M = np.zeros((4, 2))
            M[k] = [0.5, 0.5]
            M[j] = [-0.5, 0.5]
            M[o] = [0.0, -1.0]
            c[o] = 1.0
            names = (f"u1 = f{k + 1} - f{j + 1}", f"u2 = f{k + 1} + f{j + 1}")
        elif kind == "two_opposing":
            i = self.failed[0]
            a, b = _next(i, 1) - 1, _next(i, 3) - 1
            M = np.zeros((4, 1))
            M[a, 0], M[b, 0] = 0.5, -0.5
            c[a] = c[b] = 0.5
            names = (f"u = f{a + 1} - f{b + 1}",)
        elif kind == "two_adjacent":
            # The rotor after the lost pair (a, at Omega_ref in the family)
            # and the other (b, at lambda Omega_ref): u = f_a - f_b.
            p, q = self.failed
            last = q if _next(p) == q else p
            a, b = _next(last, 1) - 1, _next(last, 2) - 1
            M = np.zeros((4, 1))
            M[a, 0], M[b, 0] = 0.5, -0.5
            c[a] = c[b] = 0.5
            names = (f"u = f{a + 1} - f{b + 1}",)
        elif kind == "three":
            j = self.active[0] - 1
            M = np.zeros((4, 1))
            M[j, 0] = 1.0
            names = (f"u = f{j + 1}",)
        elif kind == "none":
            # Roll, pitch and yaw inputs of the nominal four-rotor controller:
            # u_r = f2 - f4, u_p = f3 - f1, u_y = f1 + f3 - f2 - f4, sum f = T_des.
            M = np.array([[0.0, -0.5, 0.25], [0.5, 0.0, -0.25],
                          [0.0, 0.5, 0.25], [-0.5, 0.0, -0.25]])
            c[:] = 0.25
            names = ("u_roll = f2 - f4", "u_pitch = f3 - f1", "u_yaw = f1 + f3 - f2 - f4")
        else:
            raise ValueError(f"rotors {','.join(map(str, self.failed))} are adjacent: no "
                             "reduced-attitude controller exists for two adjacent lost rotors; "
                             "supported: one rotor, two opposing rotors (1,3 or 2,4), three rotors")
        return M, c, names

    def label(self) -> str:
        """"none" or the comma list ("2,4")."""
        return "none" if not self.failed else ",".join(map(str, self.failed))

    def port_label(self) -> str:
        """"nominal" or "lost_2_4" (system and port names)."""
        return port_label(self.failed)


def adjacent_refusal(case: "FailureCase", what: str) -> ValueError:
    """The error of a part of the tool that does not fly two adjacent lost
    rotors (planning, missions, the live view, the certified regions)."""
    return ValueError(f"rotors {case.label()} are adjacent: {what} does not fly two adjacent "
                      "lost rotors (their controller recovers only when the second rotor goes "
                      "during the one-lost spin, with about 7 m of altitude to spare; "
                      "docs/control.md section 13); supported: one rotor, two opposing rotors "
                      "(1,3 or 2,4), three rotors")


def check_no_adjacent_stage(failures, what: str) -> None:
    """Raise :func:`adjacent_refusal` if any stage of the staged ``failures``
    (RotorFailure-like: ``rotors``, ``time``) leaves two adjacent rotors lost."""
    stage = set()
    for f in sorted(failures, key=lambda f: f.time):
        stage |= set(f.rotors)
        case = FailureCase.of(sorted(stage))
        if case.kind == "two_adjacent":
            raise adjacent_refusal(case, what)


def controllable_lost_sets() -> Tuple[Tuple[int, ...], ...]:
    """The lost-rotor sets the detectors decide and the planner, the
    missions and the live view fly: the four single losses, the two
    opposing pairs and the four triples.  Two adjacent lost rotors have a
    controller (docs/control.md section 13) but recover only from the
    one-lost spin, so they are left out here."""
    import itertools
    out = []
    for n in (1, 2, 3):
        for c in itertools.combinations((1, 2, 3, 4), n):
            if FailureCase(c).kind != "two_adjacent":
                out.append(c)
    return tuple(out)
