"""Reduced-attitude linearisations and controllability (paper section VI.B).

Two ways of forming (A, B) about a relaxed hover, both from the autodiff
linearisation of our own reduced model (never hand-typed matrices):

- ``"consistent"``: n_z eliminated through |n| = 1 (``n_z = sqrt(1 - n_x^2 - n_y^2)``
  adds ``dA/dn_z * dn_z/dn_{x,y}`` to the n_x, n_y columns), and B taken
  through the case's input map ``f = M u + c T_des`` and ``Omega = sqrt(f / k)``
  of the rotor-speed Jacobian, so every effect of an input (including the
  gyroscopic one and the opposite rotor's yaw torque) is kept.
- ``"paper"``: the paper's own construction, to reproduce (19)-(26), (32),
  (34): the n_z row and column of (16) dropped, and B as printed, with
  b1 = l/Jxx, b2 = l/Jyy, b3 = (d/k)/Jzz (its B(3) puts b3, not 2 b3, on u2:
  VEHICLE.md item 3).  Defined for the paper's rotor sets only
  (4; 2 and 4; 2, 3 and 4).

Reduced states: one lost rotor (n_x, n_y, p, q, r); two opposing and three
lost (n_x, n_y, p, q) - the paper drops r, which the single input cannot
steer; ``include_r=True`` keeps it to show the rank loss.
"""

import dataclasses as dc
from typing import Tuple

import numpy as np

from .equilibrium import Equilibrium
from .failure_cases import FailureCase
from .params import VehicleParams
from .reduced_attitude import linearize_reduced_attitude

FORMS = ("consistent", "paper")
_NAMES = ("n_x", "n_y", "n_z", "p", "q", "r")
PAPER_CASES = {(4,): "one", (2, 4): "two_opposing", (2, 3, 4): "three"}


@dc.dataclass
class ReducedLinearization:
    A: np.ndarray
    B: np.ndarray
    states: Tuple[str, ...]
    inputs: Tuple[str, ...]
    form: str

    @property
    def controllability_matrix(self) -> np.ndarray:
        n = self.A.shape[0]
        blocks, M = [], self.B
        for _ in range(n):
            blocks.append(M)
            M = self.A @ M
        return np.hstack(blocks)

    @property
    def rank(self) -> int:
        C = self.controllability_matrix
        s = np.linalg.svd(C, compute_uv=False)
        return int(np.sum(s > 1e-9 * s[0]))


def state_indices(case: FailureCase, include_r: bool | None = None):
    """Indices into (n_x, n_y, n_z, p, q, r) of the case's reduced state."""
    if include_r is None:
        include_r = case.kind == "one"
    return [0, 1, 3, 4] + ([5] if include_r else [])


def reduced_linearization(eq: Equilibrium, vehicle: VehicleParams | None = None,
                          form: str = "consistent",
                          include_r: bool | None = None,
                          at_equilibrium: bool = True) -> ReducedLinearization:
    """(A, B) of the case's reduced attitude about ``eq`` in the given form.

    ``at_equilibrium=False`` allows a point that is not an equilibrium.
    """
    if form not in FORMS:
        raise ValueError(f"linearisation form {form!r} is unknown: allowed {FORMS}")
    vp = vehicle or VehicleParams()
    case = eq.case
    M, _, input_names = case.input_map()
    A6, B_Omega = linearize_reduced_attitude(vp, case.health, eq.n, eq.omega_body,
                                             eq.rotor_speeds,
                                             tol=1e-5 if at_equilibrium else None)
    idx = state_indices(case, include_r)
    names = tuple(_NAMES[i] for i in idx)
    if form == "consistent":
        A = A6.copy()
        # n_z = sqrt(1 - n_x^2 - n_y^2): chain rule into the n_x, n_y columns.
        A[:, 0] += A6[:, 2] * (-eq.n[0] / eq.n[2])
        A[:, 1] += A6[:, 2] * (-eq.n[1] / eq.n[2])
        # Omega_i = sqrt(f_i / k): dOmega_i/df_i = 1 / (2 k Omega_i), active rotors only.
        active = eq.rotor_speeds > 0
        dO_df = np.zeros(4)
        dO_df[active] = 1.0 / (2.0 * vp.k_thrust * eq.rotor_speeds[active])
        B6 = B_Omega @ np.diag(dO_df) @ M
        return ReducedLinearization(A[np.ix_(idx, idx)], B6[idx, :], names, input_names, form)
    # The paper's construction.
    if case.failed not in PAPER_CASES:
        raise ValueError(f"the paper's form is defined for rotor sets {list(PAPER_CASES)}; "
                         f"got {list(case.failed)} (use form='consistent')")
    b1, b2 = vp.arm_length / vp.Jxx, vp.arm_length / vp.Jyy
    b3 = (vp.d_drag / vp.k_thrust) / vp.Jzz
    rows = {3: 0, 4: 1, 5: 2}  # (p, q, r) rows of the printed B
    kind = case.kind
    if kind == "one":  # (20)
        Bp = np.array([[0.0, -b1], [b2, 0.0], [0.0, b3]])
    elif kind == "two_opposing":  # (24)
        Bp = np.array([[0.0], [b2], [0.0]])
    else:  # (26)
        Bp = np.array([[0.0], [-b2], [0.0]])
    B6 = np.zeros((6, Bp.shape[1]))
    for i, j in rows.items():
        B6[i] = Bp[j]
    return ReducedLinearization(A6[np.ix_(idx, idx)], B6[idx, :], names, input_names, form)


def paper_constants(vehicle: VehicleParams | None = None, eq: Equilibrium | None = None) -> dict:
    """The constants (27) of the paper for this vehicle (and an equilibrium)."""
    vp = vehicle or VehicleParams()
    out = {
        "a1": (vp.Jyy - vp.Jzz) / vp.Jxx, "a2": (vp.Jzz - vp.Jxx) / vp.Jyy,
        "a3": (vp.Jxx - vp.Jyy) / vp.Jzz, "a6": -vp.gamma_yaw / vp.Jzz,
        "b1": vp.arm_length / vp.Jxx, "b2": vp.arm_length / vp.Jyy,
        "b3": (vp.d_drag / vp.k_thrust) / vp.Jzz,
    }
    if eq is not None:
        spin = np.array(vp.rotor_spin)
        Onet = float(np.sum(spin * eq.case.health * eq.rotor_speeds))
        out["Omega_net"] = Onet
        out["a4"] = -vp.Jr * Onet / vp.Jxx
        out["a5"] = vp.Jr * Onet / vp.Jyy
    return out
