"""The polynomial closed loop of a failure case's reduced-attitude loop
(see the package doc)."""

from __future__ import annotations

import dataclasses as dc
from typing import List, Tuple

import numpy as np

from .. import dynamics
from ..config import Config
from ..control.design import CaseDesign, design_case
from ..failure_cases import FailureCase, adjacent_refusal

# Default Taylor order of the polynomial model [-] (cubic: V_dot of degree 4).
DEFAULT_ORDER = 3
# Default number of states flown inside each certified set [-].
DEFAULT_SAMPLES = 100
# Open-source SDP solvers of the pip wheel, in order of preference.
SOLVERS = ("Clarabel", "CSDP", "SCS")
FULL_NAMES = {0: "n_x", 1: "n_y", 3: "p", 4: "q", 5: "r", 6: "yaw"}
# The four-rotor case, as the CLI spells it.
CASES = ((), (4,), (1,), (2,), (3,), (1, 3), (2, 4), (2, 3, 4))


@dc.dataclass
class ClosedLoopModel:
    """The polynomial closed loop of one case (see the module doc)."""

    case: FailureCase
    design: CaseDesign
    coordinates: Tuple[str, ...]
    x: np.ndarray  # symbolic Variables (n,), the errors from the equilibrium
    f: np.ndarray  # symbolic Expressions (n,), polynomial x_dot
    order: int  # Taylor order [-]
    A: np.ndarray  # Jacobian of f at 0 (n x n) [1/s]
    # Rotor thrusts asked for, f_i = f_bar_i + G_i x [N] (affine: rows for
    # the active rotors), and the rotors' upper limit k Omega_max^2 [N].
    thrust_bar: np.ndarray
    thrust_gain: np.ndarray
    thrust_max: float
    active: Tuple[int, ...]  # indices 0-3 of the spinning rotors
    x_bar: dict  # equilibrium values: n (3,), w (3,) [rad/s], rotor_speeds (4,) [rad/s]
    vehicle: object = None  # the VehicleParams of the model

    @property
    def size(self) -> int:
        return len(self.coordinates)

    def poly_terms(self):
        """Per component, (coefficients (k,), exponents (k, n)) of the
        polynomial: for the batched evaluation of :meth:`evaluate`."""
        if getattr(self, "_terms", None) is None:
            from pydrake.symbolic import Polynomial
            terms = []
            for fi in self.f:
                p = Polynomial(fi, self.x)
                coefs, exps = [], []
                for mono, c in p.monomial_to_coefficient_map().items():
                    coefs.append(float(c.Evaluate()))
                    exps.append([mono.degree(v) for v in self.x])
                terms.append((np.array(coefs), np.array(exps, dtype=int).reshape(-1, self.size)))
            self._terms = terms
        return self._terms

    def evaluate(self, X: np.ndarray) -> np.ndarray:
        """x_dot of the polynomial model at states X (N, n) -> (N, n)."""
        X = np.atleast_2d(X)
        out = np.zeros_like(X)
        top = self.order + 1
        powers = np.stack([X ** k for k in range(top + 1)], axis=0)  # (top+1, N, n)
        for i, (c, E) in enumerate(self.poly_terms()):
            acc = np.zeros(X.shape[0])
            for cj, ej in zip(c, E):
                term = np.full(X.shape[0], cj)
                for v in np.flatnonzero(ej):
                    term = term * powers[ej[v], :, v]
                acc += term
            out[:, i] = acc
        return out


def quiet_objects(fn):
    """Run ``fn`` without numpy's floating-point RuntimeWarnings: numpy
    products of object arrays of symbolic Expressions report spurious
    "invalid value" warnings."""
    import functools
    import warnings

    @functools.wraps(fn)
    def wrapper(*args, **kwargs):
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", RuntimeWarning)
            return fn(*args, **kwargs)
    return wrapper


def _expr(e):
    """``e`` as a symbolic Expression (it may be a float or a Variable)."""
    from pydrake.symbolic import Expression
    return e if isinstance(e, Expression) else Expression(e)


def _clean(e, x, tol: float = 1e-12):
    """A polynomial expression without the round-off terms (|c| < tol)."""
    from pydrake.symbolic import Polynomial
    return Polynomial(e, x).RemoveTermsWithSmallCoefficients(tol).ToExpression()


def _coordinates(design: CaseDesign) -> Tuple[List[str], bool, int]:
    """(names, r appended, integral states) of a design's reduced loop."""
    names = [FULL_NAMES[i] for i in design.state_idx]
    extra_r = 5 not in design.state_idx and 6 not in design.state_idx
    if extra_r:
        names.append("r")
    k_int = design.final.K_i.shape[1]
    names += [f"z_{i}" for i in range(k_int)]
    return names, extra_r, k_int


@quiet_objects
def closed_loop_model(failed, config: Config, order: int = DEFAULT_ORDER) -> ClosedLoopModel:
    """The polynomial reduced-attitude closed loop of a case (module doc).

    Raises ValueError for two adjacent rotors (not certified yet).
    """
    from pydrake.symbolic import Expression, MakeVectorVariable, TaylorExpand, sqrt

    vp, controller = config.vehicle, config.controller
    case = failed if isinstance(failed, FailureCase) else FailureCase.of(failed)
    if case.kind == "two_adjacent":
        raise adjacent_refusal(case, "the certificate (not built yet)")
    design = design_case(case, vp, controller)
    pt = design.final
    names, extra_r, k_int = _coordinates(design)
    n = len(names)
    x = MakeVectorVariable(n, "x")
    X = dict(zip(names, x))
    nb, wb = pt.n_bar, pt.w_bar
    zero = Expression(0.0)
    nx = nb[0] + X["n_x"]
    ny = nb[1] + X["n_y"]
    nz = sqrt(1.0 - nx * nx - ny * ny)  # the unit vector's third component (n_z > 0)
    w = [wb[0] + X["p"], wb[1] + X["q"], wb[2] + X["r"]]
    full = {0: X["n_x"], 1: X["n_y"], 3: X["p"], 4: X["q"], 5: X["r"],
            6: X.get("yaw", zero)}
    err = np.array([full[i] for i in design.state_idx])
    z = np.array([X[f"z_{i}"] for i in range(k_int)])
    T = vp.mass * vp.gravity / pt.n_z  # T_des = |F_des| / n_z_bar [N], F_des = m g e3
    u = pt.u_rel * T - pt.K @ err
    if k_int:
        u = u - pt.K_i @ z
    thrust = design.M @ u + design.c * T  # [N]
    health = case.health.tolist()
    active = tuple(i for i in range(4) if health[i] > 0)
    omega = [sqrt(thrust[i] / (vp.k_thrust * health[i])) if i in active else zero
             for i in range(4)]
    xd = dynamics.reduced_attitude_derivatives([nx, ny, nz], w, omega, health, vp)
    rates = {"n_x": xd[0], "n_y": xd[1], "p": xd[3], "q": xd[4], "r": xd[5]}
    if "yaw" in X:  # Z-Y-X yaw: psi_dot = (q n_y + r n_z) / (1 - n_x^2)
        rates["yaw"] = (w[1] * ny + w[2] * nz) / (1.0 - nx * nx)
    # The integrated combination C_int (x - x_bar) of the design's state.
    for i in range(k_int):
        rates[f"z_{i}"] = sum(pt.C_int[i, j] * err[j] for j in range(len(err)))
    at0 = {v: 0.0 for v in x}
    f = np.array([_clean(TaylorExpand(_expr(rates[name]), at0, order), x) for name in names])
    A = np.array([[float(fi.Differentiate(v).Evaluate(at0)) for v in x] for fi in f])
    # Thrusts: affine in x by construction.
    tb = np.array([float(_expr(thrust[i]).Evaluate(at0)) for i in active])
    G = np.array([[float(_expr(thrust[i]).Differentiate(v).Evaluate(at0)) for v in x]
                  for i in active])
    xbar = {"n": nb.copy(), "w": wb.copy(), "rotor_speeds": pt.rotor_speeds.copy()}
    return ClosedLoopModel(case, design, tuple(names), x, f, int(order), A, tb, G,
                           vp.k_thrust * vp.max_rotor_speed ** 2, active, xbar, vp)
