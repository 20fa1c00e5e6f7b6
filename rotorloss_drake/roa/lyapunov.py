"""The Lyapunov function (the LQR's Riccati solution) and the largest
sublevel set an SOS program certifies (see the package doc)."""

from __future__ import annotations

import dataclasses as dc
import math
import time
from typing import List, Optional, Tuple

import numpy as np

from ..config import Config
from ..control.design import CaseDesign, _weights
from .model import FULL_NAMES, SOLVERS, ClosedLoopModel, quiet_objects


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

    pt = design.final
    controller = config.controller
    w = _weights(controller, design.case.kind)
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
    design_names = [FULL_NAMES[i] for i in design.state_idx] + \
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


@quiet_objects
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


@quiet_objects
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
    from pydrake.solvers import MathematicalProgram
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
    return maximise_level(prog, rho, sid, t0)


def maximise_level(prog, rho, solver_id, t0: float) -> Tuple[float, float]:
    """(rho, seconds since ``t0``): solve ``prog`` maximising the level
    variable ``rho``; 0 when the solver finds no certificate."""
    from pydrake.solvers import MakeSolver
    prog.AddLinearCost(-rho)
    result = MakeSolver(solver_id).Solve(prog)
    elapsed = time.perf_counter() - t0
    if not result.is_success():
        return 0.0, elapsed
    r = float(result.GetSolution(rho))
    return (r if math.isfinite(r) and r > 0 else 0.0), elapsed
