"""LQR synthesis on the autodiff linearisation of our own reduced model.

For each failure case a :class:`CaseDesign` holds the equilibrium, the
reduced state, the input map and the gains; for one lost rotor it holds a
schedule of them over lambda (see :class:`TransitionParams`).
"""

import copy
import dataclasses as dc
from typing import List, Optional, Tuple

import numpy as np
from pydrake.systems.controllers import (
    DiscreteTimeLinearQuadraticRegulator,
    FiniteHorizonLinearQuadraticRegulator,
    FiniteHorizonLinearQuadraticRegulatorOptions,
    LinearQuadraticRegulator,
)
from pydrake.systems.primitives import LinearSystem

from .. import cache
from ..config import KeyedCache, dataclass_key
from ..controllability import reduced_linearization, state_indices
from ..equilibrium import Equilibrium, minimum_rate_equilibrium, solve_equilibrium
from ..failure_cases import FailureCase
from ..params import VehicleParams
from ..reduced_attitude import linearize_reduced_attitude
from .params import ControllerParams, LqrWeights


@dc.dataclass
class DesignPoint:
    """Gains about one equilibrium (or the level hover for the nominal case)."""

    lam: Optional[float]
    n_bar: np.ndarray  # world vertical / desired thrust direction in B at equilibrium (3,)
    w_bar: np.ndarray  # body rates [rad/s] (3,)
    u_rel: np.ndarray  # equilibrium reduced input per newton of total thrust [-]
    n_z: float  # n_bar[2]: the share of thrust along n [-]
    K: np.ndarray  # state feedback [N per state unit] (m x n_state)
    K_i: np.ndarray  # feedback on the integrals of C_int x (m x k), k = 0-2
    A: np.ndarray
    B: np.ndarray
    rotor_speeds: np.ndarray  # equilibrium rotor speeds [rad/s]
    C_int: Optional[np.ndarray] = None  # (k x n) integrated combinations of the state
    r: Optional[float] = None  # yaw rate of a spin-up point [rad/s] (None: an equilibrium)


@dc.dataclass
class CaseDesign:
    case: FailureCase
    M: np.ndarray  # f = M u + c T
    c: np.ndarray
    state_idx: List[int]  # into (n_x, n_y, n_z, p, q, r) [+ 6 = yaw for the nominal case]
    input_names: Tuple[str, ...]
    points: List[DesignPoint]
    # (T_max n_z - m g) / (m g) at the final point, T_max with the equilibrium's
    # speed pattern scaled until one rotor reaches Omega_max [-].
    thrust_margin: float = 0.0
    # One lost rotor: the design of "its opposite rotor lost too", flown first
    # (level spin-up, see TransitionParams), and the map of that design's
    # inputs into this case's inputs: u_this = L u_spinup + l T_des.
    spinup: Optional["CaseDesign"] = None
    spinup_L: Optional[np.ndarray] = None
    spinup_l: Optional[np.ndarray] = None
    # Two opposing lost: design points along the spin-up from r = 0 to r_bar
    # (frozen-time linearisations of the level, spinning-up attitude), used
    # while the measured yaw rate is below r_bar.
    rate_points: List[DesignPoint] = dc.field(default_factory=list)
    # Two adjacent lost: the mirrored member of the equilibrium family (the
    # other remaining rotor the faster, lambda -> 1 / lambda), which spins
    # the other way; flown while the measured yaw rate has its sign
    # (ReducedAttitudeController.phase).
    mirror: Optional["CaseDesign"] = None

    @property
    def scheduled(self) -> bool:
        return len(self.points) > 1

    @property
    def final(self) -> DesignPoint:
        return self.points[-1]

    def at_rate(self, r: float) -> DesignPoint:
        """The spin-up point at yaw rate ``r`` (|r| measured), interpolated in K."""
        pts = self.rate_points
        r = abs(r)
        if not pts or r >= pts[-1].r:
            return self.final
        rs = [p.r for p in pts]
        i = max(0, int(np.searchsorted(rs, r)) - 1)
        a, b = pts[i], pts[i + 1]
        return _rate_point(a, b, (r - a.r) / (b.r - a.r), r)

    def at_rate_columns(self, r):
        """:meth:`at_rate` for the yaw rates ``r`` (N,) of N vehicles:
        [(vehicle indices, point)], the vehicles of one rate segment sharing a
        point whose gain K is stacked per vehicle (N_g, m, k); equal, vehicle
        by vehicle, to :meth:`at_rate`."""
        pts = self.rate_points
        r = np.abs(np.asarray(r, float))
        if not pts:
            return [(np.arange(len(r)), self.final)]
        out = []
        top = r >= pts[-1].r
        if top.any():
            out.append((np.flatnonzero(top), self.final))
        rs = [p.r for p in pts]
        seg = np.maximum(0, np.searchsorted(rs, r) - 1)
        for i in np.unique(seg[~top]):
            js = np.flatnonzero(~top & (seg == i))
            a, b = pts[i], pts[i + 1]
            out.append((js, _rate_point(a, b, (r[js] - a.r) / (b.r - a.r), r[js])))
        return out

    def at(self, lam: Optional[float]) -> DesignPoint:
        """The design point at ``lam``, interpolated linearly between samples."""
        pts = self.points
        if len(pts) == 1 or lam is None or lam >= pts[-1].lam:
            return pts[-1]
        if lam <= pts[0].lam:
            return pts[0]
        lams = [p.lam for p in pts]
        i = int(np.searchsorted(lams, lam)) - 1
        a, b = pts[i], pts[i + 1]
        return _mixed_point(a, b, (lam - a.lam) / (b.lam - a.lam), lam)

    def at_columns(self, lam):
        """:meth:`at` for the lambdas ``lam`` (N,) of N vehicles (None: the
        final point for all): [(vehicle indices, point)], the vehicles at a
        sample point sharing it, those between two samples sharing a point
        whose fields are stacked per vehicle (vectors (k, N_g), gains
        (N_g, m, k)); equal, vehicle by vehicle, to :meth:`at`."""
        pts = self.points
        if lam is None or len(pts) == 1:
            return [(slice(None), pts[-1])]
        lam = np.asarray(lam, float)
        out = []
        top, low = lam >= pts[-1].lam, lam <= pts[0].lam
        low &= ~top
        for mask, p in ((top, pts[-1]), (low, pts[0])):
            if mask.any():
                out.append((np.flatnonzero(mask), p))
        inner = ~(top | low)
        lams = [p.lam for p in pts]
        seg = np.searchsorted(lams, lam) - 1
        for i in np.unique(seg[inner]):
            js = np.flatnonzero(inner & (seg == i))
            a, b = pts[i], pts[i + 1]
            out.append((js, _mixed_point(a, b, (lam[js] - a.lam) / (b.lam - a.lam), lam[js])))
        return out


def _mixed_point(a: DesignPoint, b: DesignPoint, s, lam) -> DesignPoint:
    """The point a fraction ``s`` from ``a`` to ``b`` (every field linear),
    at ``lam``; ``s`` (N,) an array: one per vehicle, the vectors stacked
    (k, N) and the gains (N, m, k) (the same products, element by element)."""
    if isinstance(s, np.ndarray):
        col = lambda x, y: (1 - s) * x[:, None] + s * y[:, None]  # noqa: E731
        gain = lambda x, y: ((1 - s)[:, None, None] * x[None]  # noqa: E731
                             + s[:, None, None] * y[None])
        n = col(a.n_bar, b.n_bar)
        n_z = n[2].copy()
    else:
        col = gain = lambda x, y: (1 - s) * x + s * y  # noqa: E731
        n = col(a.n_bar, b.n_bar)
        n_z = float(n[2])
    return DesignPoint(lam, n, col(a.w_bar, b.w_bar), col(a.u_rel, b.u_rel), n_z,
                       gain(a.K, b.K), gain(a.K_i, b.K_i), a.A, a.B,
                       col(a.rotor_speeds, b.rotor_speeds))


def _rate_point(a: DesignPoint, b: DesignPoint, s, r) -> DesignPoint:
    """``b`` with its gain a fraction ``s`` from ``a``'s and its rate ``r``;
    ``s`` (N,) an array: the gain stacked per vehicle (N, m, k)."""
    # A shallow copy, not dc.replace (which re-runs __init__): this runs at
    # every controller sample.
    p = copy.copy(b)
    if isinstance(s, np.ndarray):
        p.K = a.K[None] + s[:, None, None] * (b.K - a.K)[None]
    else:
        p.K = a.K + s * (b.K - a.K)
    p.r = r
    return p


def zoh_discretize(A, B, period: float):
    """(Ad, Bd) of x' = A x + B u with u held over ``period`` [s]: the
    exponential of [[A, B], [0, 0]] period."""
    from scipy.linalg import expm
    n, m = A.shape[0], B.shape[1]
    E = np.zeros((n + m, n + m))
    E[:n, :n], E[:n, n:] = A, B
    F = expm(E * period)
    return F[:n, :n], F[:n, n:]


def lqr_gain(A, B, weights: LqrWeights, integral: bool = False, horizon: float = 0.0,
             C_int=None, period: float = 0.0):
    """K (and K_i for the integrals of ``C_int x``, k = len(Q_integral) rows,
    default the first k states) by Drake's LQR on the augmented system.

    ``horizon`` > 0 uses Drake's FiniteHorizonLinearQuadraticRegulator on
    the same (A, B) over [0, horizon] with zero terminal cost (eqs. 28-31),
    and returns its gain at t = 0.  ``period`` > 0 uses Drake's
    DiscreteTimeLinearQuadraticRegulator on the zero-order-hold
    discretisation at that period [s], with Q and R times the period (the
    same cost per second).
    """
    n, m = A.shape[0], B.shape[1]
    if len(weights.Q) != n or len(weights.R) != m:
        raise ValueError(f"LQR weights need {n} Q entries and {m} R entries, got "
                         f"{len(weights.Q)} and {len(weights.R)}")
    Q = np.diag(weights.Q)
    R = np.diag(weights.R)
    k = len(weights.Q_integral) if integral else 0
    if integral:
        Aa = np.zeros((n + k, n + k))
        Aa[:n, :n] = A
        C = np.eye(n)[:k] if C_int is None else np.asarray(C_int, float).reshape(k, n)
        Aa[n:, :n] = C
        Ba = np.vstack([B, np.zeros((k, m))])
        Qa = np.zeros((n + k, n + k))
        Qa[:n, :n] = Q
        Qa[n:, n:] = np.diag(weights.Q_integral)
        A, B, Q = Aa, Ba, Qa
    if period > 0:
        Ad, Bd = zoh_discretize(A, B, period)
        try:
            K, _ = DiscreteTimeLinearQuadraticRegulator(Ad, Bd, Q * period, R * period)
        except RuntimeError as e:
            raise ValueError(f"discrete LQR design failed at period {period:g} s: "
                             f"{str(e).splitlines()[0][:80]}") from None
    elif horizon > 0:
        sys = LinearSystem(A, B, np.zeros((0, A.shape[0])), np.zeros((0, m)))
        ctx = sys.CreateDefaultContext()
        sys.get_input_port().FixValue(ctx, np.zeros(m))
        opts = FiniteHorizonLinearQuadraticRegulatorOptions()
        res = FiniteHorizonLinearQuadraticRegulator(sys, ctx, 0.0, horizon, Q, R, opts)
        K = np.asarray(res.K.value(0.0))
    else:
        try:
            K, _ = LinearQuadraticRegulator(A, B, Q, R)
        except RuntimeError as e:
            raise ValueError(f"LQR design failed for Q = {list(np.diag(Q))}, R = "
                             f"{list(np.diag(R))}: the (augmented) pair is not stabilisable "
                             f"or Q not detectable ({str(e).splitlines()[0][:60]}...)") from None
    if integral:
        return K[:, :n], K[:, n:]
    return K, np.zeros((m, 0))


def _lqr_period(control: ControllerParams) -> float:
    """The period a discrete LQR design is made at [s]; 0: continuous."""
    return control.period if control.lqr_form == "discrete" else 0.0


def _weights(control: ControllerParams, kind: str) -> LqrWeights:
    return {"one": control.one, "two_opposing": control.two_opposing, "three": control.three,
            "two_adjacent": control.two_adjacent, "none": control.nominal}[kind]


def _point_from_equilibrium(eq: Equilibrium, vp, control, weights, form, horizon) -> DesignPoint:
    lin = reduced_linearization(eq, vp, form=form)
    integral = len(weights.Q_integral) > 0
    C_int = integrated_outputs(lin.A, lin.B, len(weights.Q_integral)) if integral else None
    K, K_i = lqr_gain(lin.A, lin.B, weights, integral, horizon, C_int, _lqr_period(control))
    M, c, _ = eq.case.input_map()
    f_bar = vp.k_thrust * eq.case.health * eq.rotor_speeds ** 2
    T_bar = float(np.sum(f_bar))
    # u_bar solves f_bar = M u + c T_bar (least squares; exact for our maps).
    u_bar = np.linalg.lstsq(M, f_bar - c * T_bar, rcond=None)[0]
    return DesignPoint(eq.lam, eq.n.copy(), eq.omega_body.copy(), u_bar / T_bar, float(eq.n[2]),
                       K, K_i, lin.A, lin.B, eq.rotor_speeds.copy(), C_int)


def integrated_outputs(A, B, k: int) -> np.ndarray:
    """Rows of the (n_x, n_y) errors to integrate.

    k = 2: both.  k = 1 (one input): the direction of the input's static
    gain on (n_x, n_y), ``g = -A^-1 B`` - the one combination an integral
    can zero; its orthogonal complement has a transmission zero at s = 0.
    This follows the rotor labels (for rotors 2, 4 lost it is n_x).
    """
    n = A.shape[0]
    C = np.zeros((k, n))
    if k == 2:
        C[0, 0] = C[1, 1] = 1.0
        return C
    g = -np.linalg.solve(A, B[:, 0])[0:2]
    C[0, 0:2] = g / np.linalg.norm(g)
    return C


def _nominal_point(vp: VehicleParams, control: ControllerParams, horizon) -> DesignPoint:
    case = FailureCase(())
    Oh = vp.hover_rotor_speed()
    n = np.array([0.0, 0.0, 1.0])
    A6, B_O = linearize_reduced_attitude(vp, case.health, n, np.zeros(3), [Oh] * 4)
    M, c, _ = case.input_map()
    B6 = B_O @ np.diag(np.full(4, 1.0 / (2.0 * vp.k_thrust * Oh))) @ M
    # States (n_x, n_y, yaw, p, q, r); at the level hover yaw_dot = r.
    idx = [0, 1, 3, 4, 5]
    A = np.zeros((6, 6))
    B = np.zeros((6, 3))
    rows = [0, 1, None, 2, 3, 4]
    for i, ri in enumerate(rows):
        if ri is None:
            A[i, 5] = 1.0
            continue
        for j, rj in enumerate(rows):
            if rj is not None:
                A[i, j] = A6[idx[ri], idx[rj]]
        B[i] = B6[idx[ri]]
    K, K_i = lqr_gain(A, B, control.nominal, False, horizon, period=_lqr_period(control))
    return DesignPoint(None, n, np.zeros(3), np.zeros(3), 1.0, K, K_i, A, B, np.full(4, Oh))


_DESIGNS = KeyedCache(64)


def _design(failed: tuple, vp: VehicleParams, control: ControllerParams,
            horizon: float) -> CaseDesign:
    case = FailureCase(failed)
    kind = case.kind
    M, c, names = case.input_map()
    if kind == "none":
        pt = _nominal_point(vp, control, horizon)
        return CaseDesign(case, M, c, [0, 1, 6, 3, 4, 5], names, [pt], thrust_margin(pt, vp))
    w = _weights(control, kind)
    form = control.linearization
    if kind == "one":
        final = (solve_equilibrium(case, vp, control.lambda_one) if control.lambda_one > 0
                 else minimum_rate_equilibrium(case, vp))
        tp = control.transition
        lams = np.linspace(min(tp.lambda_start, final.lam), final.lam, max(tp.samples, 2))
        pts = [_point_from_equilibrium(solve_equilibrium(case, vp, float(lam)), vp, control, w,
                                       form, horizon) for lam in lams[:-1]]
        pts.append(_point_from_equilibrium(final, vp, control, w, form, horizon))
        i = case.failed[0]
        pair = design_case(sorted({i, (i + 1) % 4 + 1}), vp, control, horizon)
        # Solve M (L u + l T) + c T = M_pair u + c_pair T for L and l.
        L = np.linalg.lstsq(M, pair.M, rcond=None)[0]
        l_T = np.linalg.lstsq(M, pair.c - c, rcond=None)[0]
        assert np.allclose(M @ L, pair.M) and np.allclose(M @ l_T + c, pair.c)
        d = CaseDesign(case, M, c, state_indices(case), names, pts, thrust_margin(pts[-1], vp),
                       pair, L, l_T)
        return d
    eq = minimum_rate_equilibrium(case, vp) if kind == "two_adjacent" else \
        solve_equilibrium(case, vp)
    pts = [_point_from_equilibrium(eq, vp, control, w, form, horizon)]
    rate_pts = []
    if kind == "two_opposing":
        rate_pts = _spinup_points(eq, pts[0], vp, control, control.spinup, form, horizon)
    elif kind == "two_adjacent":
        rate_pts = _spinup_points(eq, pts[0], vp, control, w, form, horizon, level=False)
        mq = solve_equilibrium(case, vp, 1.0 / eq.lam)
        mp = [_point_from_equilibrium(mq, vp, control, w, form, horizon)]
        mirror = CaseDesign(case, M, c, state_indices(case), names, mp,
                            thrust_margin(mp[-1], vp),
                            rate_points=_spinup_points(mq, mp[0], vp, control, w, form, horizon,
                                                       level=False))
        return CaseDesign(case, M, c, state_indices(case), names, pts,
                          thrust_margin(pts[-1], vp), rate_points=rate_pts, mirror=mirror)
    return CaseDesign(case, M, c, state_indices(case), names, pts, thrust_margin(pts[-1], vp),
                      rate_points=rate_pts)


def _spinup_points(eq: Equilibrium, final: DesignPoint, vp, control, weights, form, horizon,
                   samples: int = 8, level: bool = True) -> List[DesignPoint]:
    """LQR gains along the spin-up, scheduled on the measured |r|.

    ``level`` (two opposing lost): at yaw rate r < r_bar the level attitude
    (n = e3, w = (0, 0, r), the equilibrium rotor speeds) is not an
    equilibrium (r still accelerates), but r changes slowly (time constant
    Jzz / gamma = 2 s) against the attitude modes, so each frozen instant is
    linearised (autodiff, no equilibrium check) and given its own LQR gain.
    At small r, roll is reached only through the rotors' gyroscopic coupling,
    which these linearisations contain and the equilibrium design does not.
    At r = 0 exactly the horizontal angular momentum is conserved (p + 5.8 n_x
    for the default vehicle) and the pair is not stabilisable, so the
    schedule starts at 10 % of r_bar and holds that gain below it.

    Not ``level`` (two adjacent lost): the frozen instants are the rates
    s w_bar (s from 0.1 to 1) with the final reduced attitude n_bar.
    """
    out = []
    r_bar = abs(eq.omega_body[2])
    sign = np.sign(eq.omega_body[2])
    for s in np.linspace(0.1, 1.0, samples)[:-1]:
        w = np.array([0.0, 0.0, sign * s * r_bar]) if level else s * eq.omega_body
        pseudo = dc.replace(eq, omega_body=w)
        lin = reduced_linearization(pseudo, vp, form=form, at_equilibrium=False)
        K, K_i = lqr_gain(lin.A, lin.B, weights, False, horizon, period=_lqr_period(control))
        out.append(dc.replace(final, K=K, K_i=K_i, A=lin.A, B=lin.B, r=float(s * r_bar),
                              w_bar=pseudo.omega_body))
    out.append(dc.replace(final, r=float(r_bar)))
    return out


def thrust_margin(pt: DesignPoint, vp: VehicleParams) -> float:
    """Thrust margin over hover of a design point (see CaseDesign.thrust_margin)."""
    scale = vp.max_rotor_speed / float(np.max(pt.rotor_speeds))
    T_max = vp.k_thrust * float(np.sum((pt.rotor_speeds * scale) ** 2))
    return T_max * pt.n_z / (vp.mass * vp.gravity) - 1.0


def design_key(control: ControllerParams) -> tuple:
    """The controller settings a design reads (weights, linearisation,
    lambda, the transition schedule, the LQR form and horizon, and the rate
    only for a discrete design), as a cache key: flights that differ only in
    detection delay, position gains or heading share their designs."""
    return dataclass_key((control.linearization, control.lambda_one, control.one,
                          control.two_opposing, control.three, control.two_adjacent,
                          control.spinup, control.nominal, control.transition,
                          control.lqr_horizon, control.lqr_form,
                          control.rate_hz if control.lqr_form == "discrete" else 0.0))


def design_case(failed, vehicle: VehicleParams, controller: ControllerParams,
                horizon: float | None = None) -> CaseDesign:
    """The (cached) controller design of a failure case (every set but all
    four rotors; two adjacent: docs/control.md section 13).  ``horizon`` [s]
    defaults to ``controller.lqr_horizon`` (0: infinite-horizon LQR)."""
    case = failed if isinstance(failed, FailureCase) else FailureCase.of(failed)
    if horizon is None:
        horizon = controller.lqr_horizon
    key = (case.failed, dataclass_key(vehicle), design_key(controller), float(horizon))
    # A new entry holds copies: later edits of the caller's objects do not leak in.
    # Behind the per-process cache, the persistent one (rotorloss_drake.cache).
    return _DESIGNS.get(key, lambda: cache.fetch(
        "design", key, lambda: _design(case.failed, copy.deepcopy(vehicle),
                                       copy.deepcopy(controller), float(horizon)),
        types=(CaseDesign, DesignPoint, FailureCase)))
