"""The polynomial closed loop of a failure case's **position loop** (issue 26):
the reduced-attitude loop of :mod:`.model` under the cascaded position
controller (eqs. 35-36: PD, integral action) and its measurement filter,
about the case's hover at a fixed set-point.

Coordinates.  A spinning hover is not an equilibrium in the world frame: its
tilted thrust turns with the body and carries the vehicle round a
centimetre circle.  The closed loop is invariant under rotations about the
world vertical (isotropic drag, a set-point fixed in W), so every vector is
written in the **body frame**, where the spinning hover is a fixed point:

- the attitude coordinates of :mod:`.model` (``n_x, n_y`` of the world
  vertical n = R_WB^T e3 [-], ``yaw`` [rad] with four rotors, ``p, q, r``
  [rad/s], ``z_i`` the attitude integral), errors from the design point;
- ``x, y, z``: R_WB^T (p - p_set) [m]; ``u, v, w``: R_WB^T v_W [m/s];
- ``fx .. fw``: the measurement filter's state, R_WB^T (s_p - p_set) and
  R_WB^T s_v [m, m/s];
- ``ix, iy, iz``: the position loop's integral R_WB^T Z [m s] (with
  integral action).

The fixed point x* of this vector field (the spinning hover's circle, its
filter lag and the integral that balances it) is found by Newton's method;
the model is its Taylor expansion in x~ = x - x*, the coordinates of the
certificate (errors from x*).

Stated modelling choices, besides those of :mod:`.model` (instantaneous
motors, continuous controller, Taylor remainder not bounded):

- the position controller's **clips and gates are inactive**: the
  acceleration clip, the carrot, the cruise-speed limit (four rotors), the
  jerk limit (four rotors) and the integral's gates (radius, closing speed,
  clamp) are linear constraints on the state to first order, and the
  level is capped (``level_caps``, closed form on each constraint's linear
  part, then checked on sampled states of the set through its cubic
  expansion) so that none of them acts inside the set;
- the rotors' thrusts stay in [0, k Omega_max^2] (the same cap as
  :func:`.lyapunov.saturation_level`, on their linear part, checked likewise);
- the drag ``vehicle.b_drag`` must be isotropic (its three entries equal),
  or the body-frame model would depend on the heading.
"""

from __future__ import annotations

import dataclasses as dc
import math
from typing import List, Tuple

import numpy as np

from .. import dynamics
from ..config import Config
from ..control.design import design_case
from ..failure_cases import FailureCase, adjacent_refusal
from .flights import plant_state, sample_in_set
from .model import DEFAULT_ORDER, ClosedLoopModel, _coordinates
from .series import Basis, evaluate, monomials, to_expression
from .series import sqrt as ssqrt

POSITION_COORDS = ("x", "y", "z", "u", "v", "w")
FILTER_COORDS = ("fx", "fy", "fz", "fu", "fv", "fw")
INTEGRAL_COORDS = ("ix", "iy", "iz")


@dc.dataclass
class Cap:
    """A constraint |g(x~)| <= limit that keeps a clip or gate of the flown
    loop inactive; g has k components (a norm over them)."""

    name: str
    limit: float  # [units of g]
    g0: np.ndarray  # g at x~ = 0 (k,)
    G: np.ndarray  # its Jacobian at 0 (k, n)
    series: list = None  # g's cubic expansion as Series (None: linear, g0 + G x~)


@dc.dataclass
class PositionLoopModel(ClosedLoopModel):
    """:class:`ClosedLoopModel` of the position loop (module doc)."""

    x_star: np.ndarray = None  # the fixed point in the absolute coordinates (n,)
    caps: List[Cap] = dc.field(default_factory=list)
    # The closed loop's rates on n scalars of the absolute coordinates (floats
    # or Series): the one evaluation every expansion of the model comes from.
    rates_fn: object = None
    # The cubic model as coefficients on a series basis (the fast evaluate).
    basis: object = None
    coef: np.ndarray = None  # (basis size, n)

    def evaluate(self, X: np.ndarray) -> np.ndarray:
        """x~_dot of the polynomial model at states X (N, n) -> (N, n)."""
        return monomials(self.basis, X) @ self.coef

    def position_radius(self, S: np.ndarray, level: float) -> float:
        """Largest distance [m] of the centre of mass from the set-point over
        the set x~^T S x~ <= level: |p*| plus the set's extent in (x, y, z)."""
        idx = [self.coordinates.index(c) for c in POSITION_COORDS[:3]]
        Si = np.linalg.inv(S)[np.ix_(idx, idx)]
        off = float(np.linalg.norm(self.x_star[idx]))
        return off + math.sqrt(max(level, 0.0) * float(np.max(np.linalg.eigvalsh(Si))))


def _cross(a, b):
    return [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]]


def _dot(a, b):
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]


def _split(vec, up, k_xy: float, k_z: float):
    """k_xy (vec - (up.vec) up) + k_z (up.vec) up: a gain per world axis
    group applied to a body-frame vector (``up`` the world vertical in B)."""
    s = _dot(up, vec)
    return [k_xy * (vec[i] - s * up[i]) + k_z * s * up[i] for i in range(3)]


def _horizontal(vec, up):
    s = _dot(up, vec)
    return [vec[i] - s * up[i] for i in range(3)]


def check_position_case(case: FailureCase, config: Config):
    """ValueError (one line) for a case with no position loop to certify."""
    vp, controller = config.vehicle, config.controller
    if case.kind == "two_adjacent":
        raise adjacent_refusal(case, "the certificate (not built yet)")
    b = [float(v) for v in vp.b_drag]
    if max(b) - min(b) > 1e-12 * max(1.0, max(abs(v) for v in b)):
        raise ValueError(f"vehicle.b_drag = {b}: the position-loop certificate needs an "
                         "isotropic drag (three equal entries)")
    design = design_case(case, vp, controller)
    margin = controller.position.min_thrust_margin
    if design.thrust_margin < margin:
        raise ValueError(
            f"rotors {case.label()} lost: no position loop to certify (thrust margin "
            f"{design.thrust_margin:.3f} < controller.position.min_thrust_margin {margin:g}: "
            "the vehicle hovers and lands)")
    return design


def _loop(V: dict, design, gains, vp, has_int: bool, sqrt):
    """The closed loop's rates (dict by coordinate), the rotor thrusts
    asked for (4) and the capped quantities (list of (name, components,
    limit)), on scalars ``V`` (floats or :class:`~.series.Series`) of the
    absolute coordinates (module doc)."""
    pt = design.final
    k_int = pt.K_i.shape[1]
    nb, wb = pt.n_bar, pt.w_bar
    ng = [nb[0] + V["n_x"], nb[1] + V["n_y"]]
    ng.append(sqrt(1.0 - ng[0] * ng[0] - ng[1] * ng[1]))
    w = [wb[0] + V["p"], wb[1] + V["q"], wb[2] + V["r"]]
    pB = [V[c] for c in POSITION_COORDS[:3]]
    vB = [V[c] for c in POSITION_COORDS[3:]]
    sp = [V[c] for c in FILTER_COORDS[:3]]
    sv = [V[c] for c in FILTER_COORDS[3:]]
    iB = [V[c] for c in INTEGRAL_COORDS] if has_int else [0.0] * 3
    # The position law (35) on the filtered state, gates open, no clip
    # (PositionController._compute_demand in its linear range).
    kp = _split([-s for s in sp], ng, gains.kp_xy, gains.kp_z)
    kd = _split(sv, ng, gains.kd_xy, gains.kd_z)
    a_pd = [kp[i] - kd[i] for i in range(3)]
    a_int = _split(iB, ng, gains.ki_xy, gains.ki_z)
    a = [a_pd[i] + a_int[i] for i in range(3)]
    F = [vp.mass * (a[i] + vp.gravity * ng[i]) for i in range(3)]
    Fn = sqrt(F[0] * F[0] + F[1] * F[1] + F[2] * F[2])
    n_des = [F[i] / Fn for i in range(3)]
    T = Fn / pt.n_z
    # The attitude law (ReducedAttitudeController._law), final design point.
    full = {0: n_des[0] - nb[0], 1: n_des[1] - nb[1], 3: V["p"], 4: V["q"], 5: V["r"],
            6: V.get("yaw", 0.0)}
    err = [full[i] for i in design.state_idx]
    z_att = [V[f"z_{i}"] for i in range(k_int)]
    m = design.M.shape[1]
    u = [pt.u_rel[j] * T - sum(pt.K[j, i] * err[i] for i in range(len(err)))
         - sum(pt.K_i[j, i] * z_att[i] for i in range(k_int)) for j in range(m)]
    thrust = [sum(design.M[r, j] * u[j] for j in range(m)) + design.c[r] * T for r in range(4)]
    health = design.case.health.tolist()
    omega = [sqrt(thrust[i] / (vp.k_thrust * health[i])) if health[i] > 0 else 0.0
             for i in range(4)]
    # The plant's own equations: attitude (6) and (4) ...
    xd = dynamics.reduced_attitude_derivatives(ng, w, omega, health, vp)
    rates = {"n_x": xd[0], "n_y": xd[1], "p": xd[3], "q": xd[4], "r": xd[5]}
    if "yaw" in V:  # Z-Y-X yaw of the body: psi_dot = (q n_y + r n_z) / (1 - n_x^2)
        rates["yaw"] = (w[1] * ng[1] + w[2] * ng[2]) / (1.0 - ng[0] * ng[0])
    for i in range(k_int):
        rates[f"z_{i}"] = sum(pt.C_int[i, j] * err[j] for j in range(len(err)))
    # ... and translation (2)/(5), from plant_derivatives in a frame with
    # R_WB^T e3 = n (the shortest rotation; every heading gives the same
    # body-frame rates as the drag is isotropic), rotated back into B.
    q = [1.0 + ng[2], ng[1], -ng[0], 0.0]
    R = dynamics.rotation_matrix(q)
    vW = [R[i][0] * vB[0] + R[i][1] * vB[1] + R[i][2] * vB[2] for i in range(3)]
    x17 = [0.0, 0.0, 0.0] + vW + q + w + omega
    vdW = dynamics.plant_derivatives(x17, [0.0] * 4, [float(h) for h in health], vp)[3:6]
    wxv, wxp = _cross(w, vB), _cross(w, pB)
    for i, c in enumerate(POSITION_COORDS[:3]):
        rates[c] = vB[i] - wxp[i]
    for i, c in enumerate(POSITION_COORDS[3:]):
        rates[c] = R[0][i] * vdW[0] + R[1][i] * vdW[1] + R[2][i] * vdW[2] - wxv[i]
    tau = gains.velocity_filter_time_constant
    wxs, wxf = _cross(w, sp), _cross(w, sv)
    for i in range(3):
        rates[FILTER_COORDS[i]] = (pB[i] - sp[i]) / tau - wxs[i]
        rates[FILTER_COORDS[3 + i]] = (vB[i] - sv[i]) / tau - wxf[i]
    if has_int:  # Z_dot = p_set - s_p, in W
        wxi = _cross(w, iB)
        for i, c in enumerate(INTEGRAL_COORDS):
            rates[c] = -sp[i] - wxi[i]
    return rates, thrust, _cap_quantities(design, gains, ng, sp, sv, iB, a_pd, has_int), a


def position_loop_model(failed, config: Config, order: int = DEFAULT_ORDER) -> PositionLoopModel:
    """The polynomial position loop of a case about its hover (module doc).

    Raises ValueError for a case without a position loop (three rotors
    lost), two adjacent rotors, or an anisotropic drag.
    """
    from pydrake.symbolic import MakeVectorVariable

    vp, controller = config.vehicle, config.controller
    case = failed if isinstance(failed, FailureCase) else FailureCase.of(failed)
    design = check_position_case(case, config)
    pt = design.final
    gains = controller.position
    att, _, _ = _coordinates(design)
    has_int = gains.ki_xy > 0 or gains.ki_z > 0
    names = list(att) + list(POSITION_COORDS) + list(FILTER_COORDS) + \
        (list(INTEGRAL_COORDS) if has_int else [])
    n = len(names)

    def run(point, basis):
        V = {c: basis.variable(i, point[i]) for i, c in enumerate(names)}
        return _loop(V, design, gains, vp, has_int, ssqrt)

    def rates_fn(values):
        rates = _loop(dict(zip(names, values)), design, gains, vp, has_int, ssqrt)[0]
        return [rates[c] for c in names]

    # The fixed point x*, by Newton's method on first-order series.
    b1 = Basis(n, 1)
    x_star = np.zeros(n)
    for _ in range(40):
        rates = run(x_star, b1)[0]
        r = np.array([rates[c].value for c in names])
        if np.max(np.abs(r)) < 1e-12:
            break
        J = np.array([rates[c].gradient() for c in names])
        x_star = x_star - np.linalg.solve(J, r)
    else:
        raise RuntimeError(f"rotors {case.label()} lost: the position loop's fixed point "
                           f"did not converge (residual {np.max(np.abs(r)):.2e})")
    basis = Basis(n, order)
    rates, thrust, caps_q, a = run(x_star, basis)
    xt = MakeVectorVariable(n, "x")
    f = np.array([to_expression(rates[c], xt) for c in names])
    A = np.array([rates[c].gradient() for c in names])
    active = tuple(i for i in range(4) if case.health[i] > 0)
    tb = np.array([thrust[i].value for i in active])
    G = np.array([thrust[i].gradient() for i in active])
    caps = []
    for name, comps, limit in caps_q:
        if not math.isfinite(limit):
            continue
        caps.append(Cap(name, float(limit), np.array([c.value for c in comps]),
                        np.array([c.gradient() for c in comps]), list(comps)))
    if not case.failed and gains.max_jerk_xy > 0:
        # d/dt of the four-rotor loop's horizontal demand, to first order:
        # its gradient times A x~ (the demand is constant at x*, w_bar = 0).
        Ga = np.array([c.gradient() for c in _horizontal(a, _up(basis, names, x_star, pt))])
        J = Ga @ A
        caps.append(Cap("jerk_xy", float(gains.max_jerk_xy), np.zeros(3), J))
    xbar = {"n": pt.n_bar.copy(), "w": pt.w_bar.copy(), "rotor_speeds": pt.rotor_speeds.copy()}
    return PositionLoopModel(case, design, tuple(names), xt, f, int(order), A, tb, G,
                             vp.k_thrust * vp.max_rotor_speed ** 2, active, xbar, vp,
                             x_star=x_star, caps=caps, rates_fn=rates_fn, basis=basis,
                             coef=np.stack([rates[c].c for c in names], axis=1))


def _up(basis, names, x_star, pt):
    """The world vertical in B as series (for the jerk cap's demand)."""
    i, j = names.index("n_x"), names.index("n_y")
    nx = basis.variable(i, x_star[i]) + pt.n_bar[0]
    ny = basis.variable(j, x_star[j]) + pt.n_bar[1]
    return [nx, ny, ssqrt(1.0 - nx * nx - ny * ny)]


def _cap_quantities(design, gains, ng, sp, sv, iB, a_pd, has_int):
    """The quantities whose size a clip or gate of the flown loop tests
    (module doc): (name, components, limit), limit inf when it is off."""
    out = []
    e_h = _horizontal([-s for s in sp], ng)  # horizontal error p_set - s_p (in B)
    e_z = -_dot(ng, sp)
    four = not design.case.failed
    out.append(("accel_xy", _horizontal(a_pd, ng), gains.max_accel_xy))
    out.append(("accel_z", [_dot(ng, a_pd)], gains.max_accel_z))
    carrot = gains.max_position_error
    if four and math.isfinite(gains.cruise_speed):
        carrot = max(carrot, gains.cruise_speed * gains.kd_xy / gains.kp_xy)
        # The velocity form's commanded speed kp/kd |e| stays below cruise_speed.
        out.append(("cruise_speed", [gains.kp_xy / gains.kd_xy * e for e in e_h],
                    gains.cruise_speed))
    out.append(("carrot_xy", e_h, carrot))
    out.append(("carrot_z", [e_z], gains.max_position_error))
    if has_int and gains.ki_xy > 0:
        out.append(("integral_radius_xy", e_h, gains.integral_radius_xy))
        out.append(("integral_speed_xy", _horizontal(sv, ng), gains.integral_speed))
        out.append(("integral_clamp_xy", [gains.ki_xy * e for e in _horizontal(iB, ng)],
                    gains.max_integral_accel_xy))
    if has_int and gains.ki_z > 0:
        out.append(("integral_radius_z", [e_z], gains.integral_radius_z))
        out.append(("integral_speed_z", [_dot(ng, sv)], gains.integral_speed))
        out.append(("integral_clamp_z", [gains.ki_z * _dot(ng, iB)],
                    gains.max_integral_accel_z))
    return out


def caps_level(model: PositionLoopModel, S: np.ndarray) -> Tuple[float, str]:
    """(rho, name): the largest level of x~^T S x~ <= rho on which every
    cap's linear part |g0 + G x~| stays below its limit (closed form:
    |g0| + sqrt(rho lambda_max(G S^-1 G^T))), and the cap that sets it."""
    Si = np.linalg.inv(S)
    best, which = math.inf, ""
    for c in model.caps:
        room = c.limit - float(np.linalg.norm(c.g0))
        if room <= 0:
            return 0.0, c.name
        lam = float(np.max(np.linalg.eigvalsh(c.G @ Si @ c.G.T)))
        if lam > 0 and room ** 2 / lam < best:
            best, which = room ** 2 / lam, c.name
    return best, which


def checked_caps_level(model: PositionLoopModel, S: np.ndarray, level: float,
                       rng: np.random.Generator, count: int = 2000,
                       shrink: float = 0.9) -> Tuple[float, int]:
    """(rho, rounds): ``level`` shrunk by ``shrink`` until every cap and
    every rotor thrust, through their cubic (thrusts: linear) expansions,
    holds on ``count`` states sampled in the set (the linear caps are
    exact only to first order)."""
    def evaluator(c):
        if c.series is not None:
            return lambda X: evaluate(c.series, X)
        return lambda X: X @ c.G.T + c.g0[None, :]
    evals = [(c, evaluator(c)) for c in model.caps]
    rounds = 0
    while level > 0 and rounds < 40:
        X = sample_in_set(S, level, count, rng)
        ok = True
        for c, ev in evals:
            if np.max(np.linalg.norm(ev(X), axis=1)) > c.limit:
                ok = False
                break
        if ok:
            th = model.thrust_bar[None, :] + X @ model.thrust_gain.T
            ok = bool(np.all(th >= 0) and np.all(th <= model.thrust_max))
        if ok:
            return level, rounds
        level *= shrink
        rounds += 1
    return 0.0, rounds


# --- The flown loop's state in the model's coordinates, and back ------------

def _R_of(quat) -> np.ndarray:
    return np.array(dynamics.rotation_matrix(list(quat)), dtype=float)


def coordinates_of(model: PositionLoopModel, x17, filt, z_att=(), z_pos=None,
                   setpoint=(0.0, 0.0, 0.0), yaw_desired: float = 0.0) -> np.ndarray:
    """x~ (n,) of a flown state: the plant state (17), the measurement
    filter's state (6) [W], the attitude integral and the position loop's
    integral (3) [W], about the set-point ``setpoint`` (3) [m]."""
    x17 = np.asarray(x17, float)
    R = _R_of(x17[6:10])
    p_set = np.asarray(setpoint, float)
    ng = R[2]  # R^T e3
    nb, wb = model.x_bar["n"], model.x_bar["w"]
    vals = {"n_x": ng[0] - nb[0], "n_y": ng[1] - nb[1], "p": x17[10] - wb[0],
            "q": x17[11] - wb[1], "r": x17[12] - wb[2],
            "yaw": math.remainder(dynamics.euler_angles(list(x17[6:10]))[2] - yaw_desired,
                                  2 * math.pi)}
    for i, zi in enumerate(z_att):
        vals[f"z_{i}"] = zi
    filt = np.asarray(filt, float)
    for names, vec in ((POSITION_COORDS[:3], x17[0:3] - p_set), (POSITION_COORDS[3:], x17[3:6]),
                       (FILTER_COORDS[:3], filt[0:3] - p_set), (FILTER_COORDS[3:], filt[3:6]),
                       (INTEGRAL_COORDS, np.zeros(3) if z_pos is None else np.asarray(z_pos))):
        for c, v in zip(names, R.T @ vec):
            vals[c] = v
    X = np.array([vals[c] for c in model.coordinates])
    return X - model.x_star


def state_of(model: PositionLoopModel, xt: np.ndarray, base17, setpoint=(0.0, 0.0, 0.0)):
    """(plant state (17), filter state (6), attitude integral, position
    integral (3) [W]) of model coordinates x~ about ``setpoint``: the
    attitude from the world vertical with the heading of ``base17``, the
    rotor speeds of ``base17``."""
    X = np.asarray(xt, float) + model.x_star
    c = dict(zip(model.coordinates, X))
    att = np.array([c[k] for k in model.coordinates if k in ("n_x", "n_y", "yaw", "p", "q", "r")
                    or k.startswith("z_")])
    shim = dc.replace(model, coordinates=tuple(k for k in model.coordinates
                                               if k in ("n_x", "n_y", "yaw", "p", "q", "r")
                                               or k.startswith("z_")))
    x17 = plant_state(shim, att, np.asarray(base17, float))
    R = _R_of(x17[6:10])
    p_set = np.asarray(setpoint, float)

    def vec(names):
        return R @ np.array([c[k] for k in names])
    x17[0:3] = p_set + vec(POSITION_COORDS[:3])
    x17[3:6] = vec(POSITION_COORDS[3:])
    filt = np.concatenate([p_set + vec(FILTER_COORDS[:3]), vec(FILTER_COORDS[3:])])
    z_att = [c[k] for k in model.coordinates if k.startswith("z_")]
    z_pos = vec(INTEGRAL_COORDS) if "ix" in c else None
    return x17, filt, z_att, z_pos
