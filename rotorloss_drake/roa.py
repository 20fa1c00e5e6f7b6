"""Certified regions of attraction of the reduced-attitude loops (issue 26).

For one failure case, about its relaxed hover (or the level hover with four
rotors), this module builds

1. a **polynomial model** of the reduced-attitude closed loop: the plant's
   own scalar-generic equations (:func:`rotorloss_drake.dynamics.reduced_attitude_derivatives`)
   evaluated on ``pydrake.symbolic`` expressions of the case's controller
   (:class:`~rotorloss_drake.control.attitude_controller.ReducedAttitudeController`'s
   law with the final design point, the mixer ``f = M u + c T``,
   ``Omega = sqrt(f / k)``), Taylor-expanded (``symbolic.TaylorExpand``) to
   ``order`` about the equilibrium.  Stated modelling choices:

   - the desired force is the hover's ``F_des = m g e3`` (the position loop
     is left out), so ``T_des = m g / n_z_bar`` is constant and ``n`` is the
     world vertical seen in the body;
   - the **motors are instantaneous** (``Omega = Omega_cmd``: the 15 ms lag
     is left out, as in the design model);
   - **no saturation inside the set**: the rotor thrusts asked for are affine
     in the state, and the certified level is capped (``level_saturation``)
     so that no thrust leaves ``[0, k Omega_max^2]`` anywhere in it; inside,
     the saturating mixer equals the model;
   - the controller is continuous (the flown one is sampled at
     ``controller.rate_hz``);
   - the Taylor remainder (of ``n_z = sqrt(1 - n_x^2 - n_y^2)``, of
     ``Omega = sqrt(f / k)`` in the gyroscopic term and of the yaw rate)
     is not bounded: the certificate is exact for the polynomial model,
     and the flights of :func:`sample_and_fly` check the true closed loop.

2. a **Lyapunov function** ``V = x~^T S x~``: S is the Riccati solution of
   the case's LQR (Drake's ``LinearQuadraticRegulator`` on the design's own
   (A, B, Q, R), integral state included); a state the design leaves out
   (the yaw rate r of two opposing and three lost rotors, decoupled to first
   order or only driven) gets the diagonal weight that maximises the
   linearised decay rate.

3. the **largest certified sublevel set** ``V <= level`` by Drake's
   ``RegionOfAttraction`` (an SOS program solved by an open-source solver
   of the pip wheel), capped by the saturation level.

State coordinates are errors from the equilibrium, named in
``coordinates``: ``n_x, n_y`` [-], ``yaw`` [rad] (four rotors), ``p, q, r``
[rad/s], ``z_n`` [s] (the integral of the integrated attitude error,
two opposing rotors).
"""

from __future__ import annotations

import dataclasses as dc
import math
import time
from typing import List, Optional, Sequence, Tuple

import numpy as np

from . import dynamics
from .config import Config
from .control.design import CaseDesign, design_case
from .failure_cases import FailureCase

# Default Taylor order of the polynomial model [-] (cubic: V_dot of degree 4).
DEFAULT_ORDER = 3
# Default number of states flown inside each certified set [-].
DEFAULT_SAMPLES = 100
# Open-source SDP solvers of the pip wheel, in order of preference.
SOLVERS = ("Clarabel", "CSDP", "SCS")
_FULL_NAMES = {0: "n_x", 1: "n_y", 3: "p", 4: "q", 5: "r", 6: "yaw"}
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
    names = [_FULL_NAMES[i] for i in design.state_idx]
    extra_r = 5 not in design.state_idx and 6 not in design.state_idx
    if extra_r:
        names.append("r")
    k_int = design.final.K_i.shape[1]
    names += [f"z_{i}" for i in range(k_int)]
    return names, extra_r, k_int


def closed_loop_model(failed, config: Config, order: int = DEFAULT_ORDER) -> ClosedLoopModel:
    """The polynomial reduced-attitude closed loop of a case (module doc).

    Raises ValueError for a case without a controller (two adjacent rotors).
    """
    from pydrake.symbolic import Expression, MakeVectorVariable, TaylorExpand, sqrt

    vp, cp = config.vehicle, config.controller
    case = failed if isinstance(failed, FailureCase) else FailureCase.of(failed)
    design = design_case(case, vp, cp)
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
                           vp.k_thrust * vp.max_rotor_speed ** 2, active, xbar)


@dc.dataclass
class Lyapunov:
    """V = x~^T S x~ on a model's coordinates."""

    S: np.ndarray  # (n x n), units 1 / (coordinate unit)^2
    source: str  # "riccati" (the LQR's own) or "lyapunov" (closed-loop Lyapunov equation)
    # Weight given to a state the design leaves out (the yaw rate r) [s^2];
    # None when the design covers every coordinate.
    extra_weight: Optional[float]
    # Decay rate of V along the linearisation, min over x of -V_dot / V [1/s].
    decay_rate: float


def _riccati(design: CaseDesign, config: Config):
    """(K, S, source) of the design's final point: Drake's LQR on the same
    (A, B, Q, R) (augmented with the integral), K checked against the flown
    gain; a finite-horizon or discrete design (whose S is not that of this
    continuous LQR) uses the closed-loop Lyapunov equation instead."""
    from pydrake.systems.controllers import LinearQuadraticRegulator
    from scipy.linalg import solve_continuous_lyapunov

    from .control.design import _weights
    pt = design.final
    cp = config.controller
    w = _weights(cp, design.case.kind)
    A, B = pt.A, pt.B
    n, m = A.shape[0], B.shape[1]
    Q, R = np.diag(w.Q), np.diag(w.R)
    K_flown = np.hstack([pt.K, pt.K_i])
    k = pt.K_i.shape[1]
    if k:
        A = np.block([[A, np.zeros((n, k))], [pt.C_int, np.zeros((k, k))]])
        B = np.vstack([B, np.zeros((k, m))])
        Q = np.block([[Q, np.zeros((n, k))], [np.zeros((k, n)), np.diag(w.Q_integral)]])
    K, S = LinearQuadraticRegulator(A, B, Q, R)
    if np.allclose(K, K_flown, rtol=1e-6, atol=1e-9):
        return K_flown, np.asarray(S), "riccati"
    Acl = A - B @ K_flown
    S = solve_continuous_lyapunov(Acl.T, -(Q + K_flown.T @ R @ K_flown))
    return K_flown, S, "lyapunov"


def decay_rate(A: np.ndarray, S: np.ndarray) -> float:
    """min over x of -V_dot / V of V = x^T S x along x_dot = A x [1/s]
    (negative: V is no Lyapunov function of the linearisation)."""
    L = np.linalg.cholesky(S)
    Li = np.linalg.inv(L)
    W = -(A.T @ S + S @ A)
    return float(np.min(np.linalg.eigvalsh(Li @ W @ Li.T)))


def lyapunov_function(model: ClosedLoopModel, config: Config) -> Lyapunov:
    """S of the LQR's Riccati solution, in the model's coordinates (module doc)."""
    design = model.design
    _, S0, source = _riccati(design, config)
    names = model.coordinates
    # Order of the design's (augmented) state: state_idx, then the integrals.
    design_names = [_FULL_NAMES[i] for i in design.state_idx] + \
        [f"z_{i}" for i in range(design.final.K_i.shape[1])]
    idx = [names.index(c) for c in design_names]
    n = len(names)
    extra = [i for i in range(n) if i not in idx]

    def full(weight):
        S = np.zeros((n, n))
        S[np.ix_(idx, idx)] = S0
        for i in extra:
            S[i, i] = weight
        return S

    if not extra:
        return Lyapunov(full(0.0), source, None, decay_rate(model.A, full(0.0)))
    # The left-out state's weight: the one of largest linearised decay rate
    # (a grid over six decades about the design's own rate weights).
    best = None
    for wgt in np.logspace(-4, 2, 61):
        rate = decay_rate(model.A, full(wgt))
        if best is None or rate > best[1]:
            best = (float(wgt), rate)
    return Lyapunov(full(best[0]), source, best[0], best[1])


def saturation_level(model: ClosedLoopModel, S: np.ndarray) -> float:
    """Largest level rho of x^T S x <= rho in which every active rotor's
    thrust asked for, f_bar_i + G_i x, stays in [0, k Omega_max^2] (so the
    saturating mixer equals the model there).  The extreme of G_i x over
    the ellipsoid is sqrt(rho G_i S^-1 G_i^T)."""
    Si = np.linalg.inv(S)
    rho = math.inf
    for fb, g in zip(model.thrust_bar, model.thrust_gain):
        margin = min(fb, model.thrust_max - fb)
        spread = float(g @ Si @ g)
        if margin <= 0:
            return 0.0
        if spread > 0:
            rho = min(rho, margin ** 2 / spread)
    return rho


def _solver_id(name: str):
    from pydrake.solvers import ClarabelSolver, CsdpSolver, ScsSolver
    cls = {"Clarabel": ClarabelSolver, "CSDP": CsdpSolver, "SCS": ScsSolver}[name]
    return cls.id(), cls().available() and cls().enabled()


def available_solvers() -> List[str]:
    """The open-source SDP solvers of SOLVERS this pydrake can run."""
    return [s for s in SOLVERS if _solver_id(s)[1]]


def whitened(model: ClosedLoopModel, S: np.ndarray):
    """(y, g): the model in coordinates y = L^T x with S = L L^T, so that
    V = y^T y; g (n,) polynomial expressions of y_dot (better conditioned
    SOS programs: n_x [-] and p [rad/s] differ by two decades)."""
    from pydrake.symbolic import MakeVectorVariable, Polynomial
    L = np.linalg.cholesky(S)
    Lti = np.linalg.inv(L.T)
    n = model.size
    y = MakeVectorVariable(n, "y")
    x_of_y = Lti @ y
    sub = {model.x[i]: x_of_y[i] for i in range(n)}
    fx = np.array([fi.Substitute(sub) for fi in model.f])
    g = L.T @ fx
    g = np.array([Polynomial(gi, y).RemoveTermsWithSmallCoefficients(1e-12).ToExpression()
                  for gi in g])
    return y, g


def sos_level(model: ClosedLoopModel, S: np.ndarray, solver: str = "Clarabel",
              multiplier_degree: int = 2) -> Tuple[float, float]:
    """(rho, solve time [s]): the largest level of V = x^T S x certified
    for the polynomial model by one SOS program on ``MathematicalProgram``
    (the equality-constrained form of Underactuated's Lyapunov chapter,
    which Drake's ``RegionOfAttraction`` also uses):

        maximise rho  s.t.  (y^T y)^d (V - rho) + lambda(y) V_dot(y)  is SOS,

    with V = y^T y in whitened coordinates, lambda a free polynomial of
    ``multiplier_degree`` and d making both terms of one degree.  Where
    V_dot = 0 away from the origin it gives V >= rho, so V_dot < 0 on
    {0 < V < rho}.  0 when the solver finds no certificate.
    """
    from pydrake.solvers import MathematicalProgram, MakeSolver
    from pydrake.symbolic import Jacobian, Polynomial, Variables

    sid, ok = _solver_id(solver)
    if not ok:
        raise ValueError(f"solver {solver} is not available in this pydrake "
                         f"(available: {', '.join(available_solvers()) or 'none'})")
    y, g = whitened(model, S)
    t0 = time.perf_counter()
    prog = MathematicalProgram()
    prog.AddIndeterminates(y)
    rho = prog.NewContinuousVariables(1, "rho")[0]
    V = y.dot(y)
    Vdot = Jacobian([V], y).dot(g)[0]
    deg_vdot = Polynomial(Vdot, y).TotalDegree()
    lam = prog.NewFreePolynomial(Variables(y), multiplier_degree).ToExpression()
    d = (multiplier_degree + deg_vdot - 2 + 1) // 2
    prog.AddSosConstraint(V ** d * (V - rho) + lam * Vdot)
    prog.AddLinearCost(-rho)
    result = MakeSolver(sid).Solve(prog)
    elapsed = time.perf_counter() - t0
    if not result.is_success():
        return 0.0, elapsed
    r = float(result.GetSolution(rho))
    return (r if math.isfinite(r) and r > 0 else 0.0), elapsed
