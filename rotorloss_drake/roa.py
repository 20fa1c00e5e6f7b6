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


def _quiet_objects(fn):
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
    names = [_FULL_NAMES[i] for i in design.state_idx]
    extra_r = 5 not in design.state_idx and 6 not in design.state_idx
    if extra_r:
        names.append("r")
    k_int = design.final.K_i.shape[1]
    names += [f"z_{i}" for i in range(k_int)]
    return names, extra_r, k_int


@_quiet_objects
def closed_loop_model(failed, config: Config, order: int = DEFAULT_ORDER) -> ClosedLoopModel:
    """The polynomial reduced-attitude closed loop of a case (module doc).

    Raises ValueError for two adjacent rotors (not certified yet).
    """
    from pydrake.symbolic import Expression, MakeVectorVariable, TaylorExpand, sqrt

    vp, cp = config.vehicle, config.controller
    case = failed if isinstance(failed, FailureCase) else FailureCase.of(failed)
    if case.kind == "two_adjacent":
        from .failure_cases import adjacent_refusal
        raise adjacent_refusal(case, "the certificate (not built yet)")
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
                           vp.k_thrust * vp.max_rotor_speed ** 2, active, xbar, vp)


@dc.dataclass
class Lyapunov:
    """V = x~^T S x~ on a model's coordinates."""

    S: np.ndarray  # (n x n), units 1 / (coordinate unit)^2
    source: str  # "riccati" (the LQR's own) or "lyapunov" (closed-loop Lyapunov equation)
    # Weight given to a state the design leaves out (the yaw rate r) [s^2];
    # None when the design covers every coordinate.
    extra_weight: Optional[float]
    # Share of the closed-loop Lyapunov solution P (A^T P + P A = -I,
    # scaled to the trace of S) added to the Riccati S [-]: 0 unless the
    # Riccati V alone does not strictly decrease (see lyapunov_candidates).
    blend: float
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
    (<= 0: V does not strictly decrease along the linearisation)."""
    L = np.linalg.cholesky(S)
    Li = np.linalg.inv(L)
    W = -(A.T @ S + S @ A)
    return float(np.min(np.linalg.eigvalsh(Li @ W @ Li.T)))


# Shares of the closed-loop Lyapunov solution tried when the Riccati V
# does not strictly decrease [-] (see lyapunov_candidates).
BLENDS = (0.0, 0.01, 0.1, 1.0, 10.0)
# Weights tried on a coordinate the design leaves out [s^2] (the yaw rate r).
EXTRA_WEIGHTS = (0.01, 0.1, 1.0, 10.0)


def lyapunov_candidates(model: ClosedLoopModel, config: Config) -> List[Lyapunov]:
    """Quadratic V of the model, the LQR's Riccati S first.

    The Riccati S covers the design's state (and its integral).  A
    coordinate the design leaves out (the yaw rate r of two opposing and
    three lost rotors) gets a diagonal weight, one candidate per value of
    EXTRA_WEIGHTS.  Where that V does not strictly
    decrease (two opposing: Q has no weight on p, q, so V_dot = 0 along
    directions the first-order closed loop does not see; three lost: r
    drives the attitude), ``blend`` b > 0 adds b tr(S)/tr(P) P, P the
    closed-loop Lyapunov solution with identity weight (V_dot strictly
    negative); one candidate per b of BLENDS whose decay rate is positive.
    """
    from scipy.linalg import solve_continuous_lyapunov
    design = model.design
    _, S0, source = _riccati(design, config)
    names = model.coordinates
    # Order of the design's (augmented) state: state_idx, then the integrals.
    design_names = [_FULL_NAMES[i] for i in design.state_idx] + \
        [f"z_{i}" for i in range(design.final.K_i.shape[1])]
    idx = [names.index(c) for c in design_names]
    n = len(names)
    extra = [i for i in range(n) if i not in idx]
    P = solve_continuous_lyapunov(model.A.T, -np.eye(n))
    out = []
    for b in BLENDS:
        def full(weight, b=b):
            S = np.zeros((n, n))
            S[np.ix_(idx, idx)] = S0
            for i in extra:
                S[i, i] = weight
            return S + b * np.trace(S) / np.trace(P) * P
        for wgt in (EXTRA_WEIGHTS if extra else (None,)):
            S = full(0.0 if wgt is None else wgt)
            rate = decay_rate(model.A, S)
            if rate > 1e-6:
                out.append(Lyapunov(S, source if b == 0 else f"{source}+lyapunov", wgt,
                                    float(b), rate))
    return out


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


@_quiet_objects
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


@_quiet_objects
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
    from pydrake.solvers import MakeSolver, MathematicalProgram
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


# --- Sampling and flying -------------------------------------------------

def sample_in_set(S: np.ndarray, level: float, count: int, rng: np.random.Generator,
                  shell: bool = False) -> np.ndarray:
    """``count`` states (count, n) uniform in volume in {x^T S x <= level}
    (``shell``: on its boundary x^T S x = level)."""
    n = S.shape[0]
    d = rng.standard_normal((count, n))
    d /= np.linalg.norm(d, axis=1, keepdims=True)
    radius = np.ones(count) if shell else rng.random(count) ** (1.0 / n)
    y = d * (radius * math.sqrt(level))[:, None]
    L = np.linalg.cholesky(S)
    return np.linalg.solve(L.T, y.T).T


def _quadratic(S, X):
    return np.einsum("ni,ij,nj->n", X, S, X)


def reduced_derivatives(model: ClosedLoopModel, X: np.ndarray) -> np.ndarray:
    """x_dot (N, n) of the true reduced closed loop (no Taylor expansion) at
    states X (N, n): n_z = sqrt(1 - n_x^2 - n_y^2), the mixer's thrusts
    clipped to [0, k Omega_max^2] and Omega = sqrt(f / k) (instantaneous
    motors, continuous controller), by the plant's own
    :func:`rotorloss_drake.dynamics.reduced_attitude_derivatives` on arrays."""
    d = model.design
    pt = d.final
    config_vp = model.vehicle
    c = {name: X[:, i] for i, name in enumerate(model.coordinates)}
    nx = pt.n_bar[0] + c["n_x"]
    ny = pt.n_bar[1] + c["n_y"]
    nz = np.sqrt(np.maximum(1.0 - nx * nx - ny * ny, 0.0))
    w = [pt.w_bar[0] + c["p"], pt.w_bar[1] + c["q"], pt.w_bar[2] + c["r"]]
    full = {0: c["n_x"], 1: c["n_y"], 3: c["p"], 4: c["q"], 5: c["r"],
            6: c.get("yaw", np.zeros(len(X)))}
    err = np.stack([full[i] for i in d.state_idx], axis=1)  # (N, k)
    T = config_vp.mass * config_vp.gravity / pt.n_z
    u = pt.u_rel[None, :] * T - err @ pt.K.T
    k_int = pt.K_i.shape[1]
    if k_int:
        z = np.stack([c[f"z_{i}"] for i in range(k_int)], axis=1)
        u = u - z @ pt.K_i.T
    f = u @ d.M.T + d.c[None, :] * T
    health = d.case.health.tolist()
    omega = [np.sqrt(np.clip(f[:, i], 0.0, model.thrust_max) / (config_vp.k_thrust * health[i]))
             if health[i] > 0 else np.zeros(len(X)) for i in range(4)]
    xd = dynamics.reduced_attitude_derivatives([nx, ny, nz], w, omega, health, config_vp)
    rates = {"n_x": xd[0], "n_y": xd[1], "p": xd[3], "q": xd[4], "r": xd[5]}
    if "yaw" in c:
        rates["yaw"] = (w[1] * ny + w[2] * nz) / (1.0 - nx * nx)
    for i in range(k_int):
        rates[f"z_{i}"] = err @ pt.C_int[i]
    return np.stack([np.broadcast_to(rates[name], (len(X),)) for name in model.coordinates],
                    axis=1)


def simulate_batch(rhs, X0: np.ndarray, duration: float, step: float = 2e-3) -> np.ndarray:
    """Final states (N, n) of x_dot = rhs(X) from X0 by classical RK4 with
    ``step`` [s] for ``duration`` [s]; a state that blows up (non-finite or
    |x| > 1e3) is frozen as NaN."""
    X = np.array(X0, dtype=float)
    alive = np.ones(len(X), bool)
    import warnings
    # Diverging states overflow before they are frozen: expected, not reported.
    with np.errstate(all="ignore"), warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)
        for _ in range(int(round(duration / step))):
            if not alive.any():
                break
            Y = X[alive]
            k1 = rhs(Y)
            k2 = rhs(Y + 0.5 * step * k1)
            k3 = rhs(Y + 0.5 * step * k2)
            k4 = rhs(Y + step * k3)
            Y = Y + step / 6.0 * (k1 + 2 * k2 + 2 * k3 + k4)
            bad = ~np.all(np.isfinite(Y), axis=1) | (np.max(np.abs(Y), axis=1) > 1e3)
            Y[bad] = np.nan
            X[alive] = Y
            alive[alive] = ~bad
    return X


# A flight converged if V at its end is below this fraction of V at its
# start, or of the certified level (and, in the full loop, it did not crash) [-].
CONVERGED_FRACTION = 0.1
FLOOR_FRACTION = 0.01


def flight_duration(model: ClosedLoopModel) -> float:
    """Duration of a convergence check [s]: 2.5 time constants of the
    slowest closed-loop mode, within [3, 10] s."""
    slow = float(np.min(np.abs(np.linalg.eigvals(model.A).real)))
    return float(np.clip(2.5 / max(slow, 1e-9), 3.0, 10.0))


def is_converged(V0, VT, level):
    """The convergence rule of every check (see CONVERGED_FRACTION)."""
    return VT <= np.maximum(CONVERGED_FRACTION * V0, FLOOR_FRACTION * level)


def converged_batch(model: ClosedLoopModel, S: np.ndarray, X0: np.ndarray, duration: float,
                    polynomial: bool, level: float) -> np.ndarray:
    """Which states of X0 converge (:func:`is_converged`) in the polynomial
    model (``polynomial``) or the true reduced loop."""
    rhs = model.evaluate if polynomial else (lambda X: reduced_derivatives(model, X))
    XT = simulate_batch(rhs, X0, duration)
    VT = _quadratic(S, np.nan_to_num(XT, nan=1e6))
    return is_converged(_quadratic(S, X0), VT, level)


def simulated_level(model: ClosedLoopModel, S: np.ndarray, start: float, upper: float,
                    polynomial: bool, rng: np.random.Generator, samples: int = 60,
                    iterations: int = 6) -> Tuple[float, bool]:
    """(rho, capped): the largest level (between ``start``, assumed good,
    and ``upper``) whose sampled boundary states V = rho all converge, by
    doubling then bisection in log rho; ``samples`` states per level.
    ``capped``: every level up to ``upper`` passed."""
    duration = flight_duration(model)

    def ok(level):
        X0 = sample_in_set(S, level, samples, rng, shell=True)
        return bool(np.all(converged_batch(model, S, X0, duration, polynomial, level)))

    lo, hi = start, None
    level = start
    while level < upper:
        level = min(2.0 * level, upper)
        if ok(level):
            lo = level
        else:
            hi = level
            break
    if hi is None:
        return lo, True
    for _ in range(iterations):
        mid = math.sqrt(lo * hi)
        if ok(mid):
            lo = mid
        else:
            hi = mid
    return lo, False


def domain_level(model: ClosedLoopModel, S: np.ndarray) -> float:
    """Largest level whose set keeps |n_x|, |n_y| below 0.99 - |n_bar| (the
    reduced coordinates stay a chart of the unit sphere) [-]."""
    Si = np.linalg.inv(S)
    out = math.inf
    for name in ("n_x", "n_y"):
        i = model.coordinates.index(name)
        room = 0.99 - float(np.linalg.norm(model.x_bar["n"][:2]))
        out = min(out, room ** 2 / Si[i, i])
    return out


def plant_state(model: ClosedLoopModel, x: np.ndarray, base: np.ndarray) -> np.ndarray:
    """The full plant state (17) of reduced error ``x`` about the hover state
    ``base`` (position, velocity and rotor speeds kept): the attitude with
    world vertical n = n_bar + (x_n_x, x_n_y, .) in B and the Z-Y-X yaw of
    ``base`` (+ x_yaw), the body rates w_bar + (x_p, x_q, x_r)."""
    from pydrake.math import RollPitchYaw, RotationMatrix
    c = dict(zip(model.coordinates, x))
    nb, wb = model.x_bar["n"], model.x_bar["w"]
    nx, ny = nb[0] + c["n_x"], nb[1] + c["n_y"]
    nz = math.sqrt(max(1.0 - nx * nx - ny * ny, 0.0))
    yaw = dynamics.euler_angles(list(base[6:10]))[2] + c.get("yaw", 0.0)
    roll, pitch = math.atan2(ny, nz), -math.asin(max(-1.0, min(1.0, nx)))
    q = RotationMatrix(RollPitchYaw(roll, pitch, yaw)).ToQuaternion()
    out = np.array(base, dtype=float)
    out[6:10] = q.wxyz()
    out[10:13] = wb + np.array([c["p"], c["q"], c["r"]])
    return out


def reduced_error(model: ClosedLoopModel, x17: np.ndarray, z=()) -> np.ndarray:
    """The reduced coordinates (n,) of a plant state (17) and integral z."""
    nb, wb = model.x_bar["n"], model.x_bar["w"]
    n = dynamics.vertical_in_body(list(x17[6:10]))
    vals = {"n_x": n[0] - nb[0], "n_y": n[1] - nb[1], "p": x17[10] - wb[0],
            "q": x17[11] - wb[1], "r": x17[12] - wb[2],
            "yaw": dynamics.euler_angles(list(x17[6:10]))[2]}
    for i, zi in enumerate(z):
        vals[f"z_{i}"] = zi
    return np.array([vals[c] for c in model.coordinates])


class FullLoopFlights:
    """Flights of the full closed loop (plant with motors and saturation,
    sampled controller, position loop holding the hover point) from reduced
    errors about the case's hover: one diagram and Simulator, reused."""

    def __init__(self, model: ClosedLoopModel, config: Config, altitude: float = 3.0):
        from .planning.flyer import ClosedLoopFlyer
        self.model = model
        self.flyer = ClosedLoopFlyer(config, model.case.failed, altitude)
        self.base = self.flyer.hover_node((0.0, 0.0)).x
        self.att = self.flyer.h.attitude_controllers[model.case.failed]
        self.k_int = self.att.design.final.K_i.shape[1]

    def fly(self, x: np.ndarray, duration: float):
        """(crashed, reduced error at the end (n,)) of a flight from error x."""
        from .builders import set_initial_conditions
        from .control.detector import FailureDetector
        from .run import advance, ground_contact
        fl, h, ctx = self.flyer, self.flyer.h, self.flyer.ctx
        x17 = plant_state(self.model, x, self.base)
        ctx.SetTime(0.0)
        set_initial_conditions(fl.diagram, h, ctx, x17, goal=(0.0, 0.0, fl.altitude),
                               filt=self.base[0:6])
        if fl.failed:
            h.detector.set_detected(h.detector.GetMyContextFromRoot(ctx),
                                    self.model.case.health, FailureDetector.NEVER)
        actx = self.att.GetMyContextFromRoot(ctx)
        c = dict(zip(self.model.coordinates, x))
        if self.k_int:
            self.att.reset_integral(actx, [c[f"z_{i}"] for i in range(self.k_int)])
        fl._log.Clear()
        flight = advance(fl.sim, h, duration, [ground_contact()], log=fl._log)
        z = self.att.integral(actx) if self.k_int else ()
        return flight.reason == "ground contact", reduced_error(self.model, flight.x_end, z)


# --- The certificate of one case -----------------------------------------

@dc.dataclass
class RoaResult:
    """The certified region of one failure case and its checks (the CLI's
    JSON, the docs' table and the figure read this one record)."""

    failed: List[int]  # lost rotors ([] = four rotors)
    coordinates: List[str]  # names of the reduced coordinates (errors from x_bar)
    equilibrium: dict  # n (3) [-], omega_body (3) [rad/s], rotor_speeds (4) [rad/s]
    order: int  # Taylor order of the polynomial model [-]
    solver: str  # the SDP solver of the SOS program
    solve_time_s: float  # wall time of the SOS program(s) [s]
    multiplier_degree: int  # degree of the SOS multiplier lambda [-]
    lyapunov_matrix: List[List[float]]  # S of V = x~^T S x~ [1 / coordinate units^2]
    lyapunov_source: str  # "riccati", or "riccati+lyapunov" (blend > 0)
    lyapunov_blend: float  # share of the closed-loop Lyapunov solution in S [-]
    extra_weight: Optional[float]  # S entry of a coordinate the design leaves out
    decay_rate: float  # of V along the linearisation [1/s]
    level: float  # the certified rho of V <= rho [-]: min(level_sos, level_saturation)
    level_sos: float  # rho certified by the SOS program for the polynomial model [-]
    level_saturation: float  # largest rho in which no rotor thrust saturates [-]
    limited_by: str  # "saturation" or "sos": which of the two sets the level
    ball_radius: float  # largest ball |x~| <= r inside the set: sqrt(rho / lambda_max(S))
    volume_radius: float  # radius of the ball of the set's volume: (rho^n / det S)^(1/2n)
    semi_axes: dict  # per coordinate, the set's extent |x_i| <= sqrt(rho (S^-1)_ii)
    vdot_max: float  # max of V_dot / V over 2000 states in the set (polynomial model) [1/s]
    sampled: dict  # {flown, converged, crashed, duration_s}: full closed-loop flights
    # Largest level whose sampled boundary states all converge [-]: in the
    # polynomial model and in the true reduced loop (saturating mixer);
    # None when not computed.
    level_simulated_polynomial: Optional[float] = None
    level_simulated_reduced: Optional[float] = None
    simulated_at_chart_limit: bool = False  # a simulated level reached domain_level
    note: str = ""

    def to_dict(self) -> dict:
        return dc.asdict(self)


def _log_volume(S, level) -> float:
    """log of the volume of {x^T S x <= level}, up to a constant."""
    if level <= 0:
        return -math.inf
    return 0.5 * S.shape[0] * math.log(level) - 0.5 * float(np.linalg.slogdet(S)[1])


def _vdot_max(model, S, level, rng, count=2000) -> float:
    X = sample_in_set(S, level, count, rng)
    V = _quadratic(S, X)
    Vd = 2.0 * np.einsum("ni,ij,nj->n", X, S, model.evaluate(X))
    return float(np.max(Vd / np.maximum(V, 1e-300)))


def certify(failed, config: Config, *, solver: str = "Clarabel", order: int = DEFAULT_ORDER,
            samples: int = DEFAULT_SAMPLES, seed: int = 0, duration: Optional[float] = None,
            simulated: bool = False, simulated_samples: int = 60,
            progress=None) -> RoaResult:
    """Certify the region of attraction of one case and fly ``samples``
    states inside it in the full closed loop (module doc).

    The multiplier degree is 0 unless that certifies less than the
    saturation level, then 2.  ``simulated``: also the levels up to which
    sampled boundary states converge in the polynomial model and in the
    true reduced loop (:func:`simulated_level`).  ``progress(i, n)`` is
    called per flight.
    """
    case = failed if isinstance(failed, FailureCase) else FailureCase.of(failed)
    model = closed_loop_model(case, config, order)
    rng = np.random.default_rng(seed)
    cands = lyapunov_candidates(model, config)
    note = ""
    if not cands:
        raise ValueError(f"rotors {case.label()} lost: no quadratic V decreases along the "
                         "linearised closed loop")
    # Pass 1, multiplier degree 0 (a fraction of a second each): the Riccati
    # V if it certifies a level, else the candidate of largest certified volume.
    t_total, scored = 0.0, []
    for lyap in cands:
        sat = saturation_level(model, lyap.S)
        rho, t = sos_level(model, lyap.S, solver, 0)
        t_total += t
        scored.append((lyap, sat, rho))
        if lyap.blend == 0 and rho > 0:
            break
    riccati = [c for c in scored if c[0].blend == 0 and c[2] > 0]
    lyap, sat, rho_sos = riccati[0] if riccati else max(
        scored, key=lambda c: _log_volume(c[0].S, min(c[1], c[2])))
    deg = 0
    # Pass 2, degree 2, where degree 0 certifies less than the saturation
    # level (at most 5 coordinates: with 6 the program takes minutes).
    if rho_sos < sat and model.size <= 5:
        rho, t = sos_level(model, lyap.S, solver, 2)
        t_total += t
        if rho > rho_sos:
            rho_sos, deg = rho, 2
    if rho_sos <= 0:
        note = "no SOS certificate found for any candidate V"
    elif lyap.blend > 0:
        note = (f"the Riccati V alone certifies nothing; S adds {lyap.blend:g} x the "
                "closed-loop Lyapunov solution")
    S = lyap.S
    level = min(rho_sos, sat)
    n = model.size
    eig = np.linalg.eigvalsh(S)
    Si = np.linalg.inv(S)
    if duration is None:
        duration = flight_duration(model)
    sampled = {"flown": 0, "converged": 0, "crashed": 0, "duration_s": duration}
    vdot = float("nan")
    lvl_poly = lvl_red = None
    sim_capped = False
    if level > 0:
        vdot = _vdot_max(model, S, level, rng)
        if samples:
            flights = FullLoopFlights(model, config)
            X0 = sample_in_set(S, level, samples, rng)
            for i, x in enumerate(X0):
                crashed, xe = flights.fly(x, duration)
                sampled["flown"] += 1
                sampled["crashed"] += int(crashed)
                ok = (not crashed) and bool(is_converged(float(x @ S @ x), float(xe @ S @ xe),
                                                         level))
                sampled["converged"] += int(ok)
                if progress:
                    progress(i + 1, samples)
        if simulated:
            upper = domain_level(model, S)
            lvl_poly, cap_p = simulated_level(model, S, level, upper, True, rng,
                                              simulated_samples)
            lvl_red, cap_r = simulated_level(model, S, level, upper, False, rng,
                                             simulated_samples)
            capped = [m for m, c in (("polynomial", cap_p), ("reduced", cap_r)) if c]
            sim_capped = bool(capped)
            if capped:
                note = (note + "; " if note else "") + (
                    f"simulated level ({', '.join(capped)}) reached the chart limit "
                    "|n_x|, |n_y| < 0.99 - |n_bar_xy| (a lower bound)")
    eq = {"n": model.x_bar["n"].tolist(), "omega_body": model.x_bar["w"].tolist(),
          "rotor_speeds": model.x_bar["rotor_speeds"].tolist()}
    return RoaResult(
        failed=list(case.failed), coordinates=list(model.coordinates), equilibrium=eq,
        order=order, solver=solver, solve_time_s=t_total, multiplier_degree=deg,
        lyapunov_matrix=S.tolist(), lyapunov_source=lyap.source, lyapunov_blend=lyap.blend,
        extra_weight=lyap.extra_weight, decay_rate=lyap.decay_rate, level=float(level),
        level_sos=float(rho_sos), level_saturation=float(sat),
        limited_by="saturation" if sat <= rho_sos else "sos",
        ball_radius=float(math.sqrt(level / eig[-1])),
        volume_radius=float((level ** n / float(np.prod(eig))) ** (0.5 / n)) if level > 0
        else 0.0,
        semi_axes={c: float(math.sqrt(level * Si[i, i])) for i, c in enumerate(model.coordinates)},
        vdot_max=vdot, sampled=sampled, level_simulated_polynomial=lvl_poly,
        level_simulated_reduced=lvl_red, simulated_at_chart_limit=sim_capped, note=note)


# --- Figure data, the table ----------------------------------------------

def slice_data(result: RoaResult, config: Config, points: int = 25) -> dict:
    """The (n_x, n_y) slice of a result's sets (the other coordinates at
    their equilibrium) and a ``points`` x ``points`` grid of states on it
    flown in the true reduced loop (saturating mixer): what the figure draws.

    Returns {"S2": 2x2 slice of S, "level", "level_simulated" (or None),
    "nx", "ny" (grid axes [-]), "converged" (points x points bool),
    "label"}.
    """
    model = closed_loop_model(result.failed, config, result.order)
    S = np.array(result.lyapunov_matrix)
    i, j = model.coordinates.index("n_x"), model.coordinates.index("n_y")
    S2 = S[np.ix_([i, j], [i, j])]
    top = max(result.level, result.level_simulated_reduced or 0.0)
    Si2 = np.linalg.inv(S2)
    ext = [1.6 * math.sqrt(top * Si2[k, k]) for k in range(2)]
    room = 0.95 - float(np.linalg.norm(model.x_bar["n"][:2]))
    ext = [min(e, room) for e in ext]
    gx, gy = np.linspace(-ext[0], ext[0], points), np.linspace(-ext[1], ext[1], points)
    X0 = np.zeros((points * points, model.size))
    XX, YY = np.meshgrid(gx, gy)
    X0[:, i], X0[:, j] = XX.ravel(), YY.ravel()
    ok = converged_batch(model, S, X0, flight_duration(model), False, result.level)
    return {"S2": S2, "level": result.level, "level_simulated": result.level_simulated_reduced,
            "nx": gx, "ny": gy, "converged": ok.reshape(points, points),
            "label": FailureCase(tuple(result.failed)).label()}


def table(results: Sequence[RoaResult]) -> str:
    """The docs' Markdown table of certified and simulated levels."""
    rows = ["| rotors lost | coordinates | V from | rho certified | limited by | "
            "ball radius | volume radius | solver time [s] | flown / converged | "
            "rho simulated, polynomial | rho simulated, reduced loop |",
            "|---|---|---|---|---|---|---|---|---|---|---|"]
    f = lambda v: "-" if v is None else f"{v:.3g}"  # noqa: E731

    def sim(v, r):  # a level at the chart limit is a lower bound
        return f(v) if v is None or not r.simulated_at_chart_limit else f"{f(v)} (limit)"
    for r in results:
        lyap = r.lyapunov_source + (f" (blend {r.lyapunov_blend:g})" if r.lyapunov_blend else "")
        rows.append(
            f"| {FailureCase(tuple(r.failed)).label()} | {', '.join(r.coordinates)} | {lyap} | "
            f"{f(r.level)} | {r.limited_by} (SOS {f(r.level_sos)}, sat. "
            f"{f(r.level_saturation)}) | {f(r.ball_radius)} | {f(r.volume_radius)} | "
            f"{r.solve_time_s:.2f} ({r.solver}, deg {r.multiplier_degree}) | "
            f"{r.sampled['flown']} / {r.sampled['converged']} | "
            f"{sim(r.level_simulated_polynomial, r)} | {sim(r.level_simulated_reduced, r)} |")
    return "\n".join(rows)


def main(argv=None) -> int:
    """``python -m rotorloss_drake.roa --table [--figure PNG] [--samples N]``:
    certify every case, print the docs' table (and write the figure)."""
    import argparse

    from .config import load_config
    ap = argparse.ArgumentParser(prog="python -m rotorloss_drake.roa")
    ap.add_argument("--table", action="store_true", help="print the Markdown table")
    ap.add_argument("--figure", default=None, help="write the slice figure (PNG) here")
    ap.add_argument("--samples", type=int, default=DEFAULT_SAMPLES,
                    help="states flown inside each set in the full closed loop")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--solver", default="Clarabel", choices=SOLVERS)
    ap.add_argument("--cases", default=None,
                    help="only these cases, ';'-separated lost-rotor lists ('none' = four "
                         "rotors), e.g. '2,4;2,3,4' (default: all of CASES)")
    ap.add_argument("--save", default=None, help="write the results (JSON) here")
    ap.add_argument("--load", default=None,
                    help="read results written by --save; compute only the cases missing")
    args = ap.parse_args(argv)
    import json
    config = load_config(None)
    results = []
    if args.load:
        with open(args.load) as fh:
            results = [RoaResult(**d) for d in json.load(fh)]
    have = {tuple(r.failed) for r in results}
    wanted = CASES if args.cases is None else [
        FailureCase.of("" if c.strip() == "none" else c).failed for c in args.cases.split(";")]
    for failed in (c for c in wanted if c not in have):
        r = certify(failed, config, solver=args.solver, samples=args.samples, seed=args.seed,
                    simulated=True)
        results.append(r)
        print(f"rotors {FailureCase(failed).label()}: rho {r.level:.4g} "
              f"({r.solve_time_s:.2f} s), {r.sampled['converged']}/{r.sampled['flown']} "
              "converged", file=__import__("sys").stderr, flush=True)
        if args.save:  # after every case: an interrupted run keeps what it did
            tmp = args.save + ".tmp"
            with open(tmp, "w") as fh:
                json.dump([x.to_dict() for x in results], fh)
            import os
            os.replace(tmp, args.save)
    order = {c: i for i, c in enumerate(CASES)}
    results.sort(key=lambda r: order.get(tuple(r.failed), len(order)))
    if args.table:
        print(table(results))
    if args.figure:
        from .plotting.roa_figures import plot_roa_slices
        plot_roa_slices([slice_data(r, config) for r in results], args.figure)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
