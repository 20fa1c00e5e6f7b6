"""Relaxed-hover equilibria after rotor loss (paper eqs. 7-12, Figs. 9-11).

At a relaxed hover the body rates are constant (w_dot = 0), the world
vertical seen in the body, ``n = e3_W`` in B, is stationary (so n is parallel
to w: ``n = eps w``, eq. 8) and the thrust balances the weight, ``T n_z = m g``
(eq. 9).  Unknowns: w (3) and a reference rotor speed Omega_ref that scales
the case's speed pattern (see :meth:`FailureCase.speed_pattern`); n follows
from w as ``w / |w|`` with the sign that makes n_z > 0.  That leaves 4
equations in 4 unknowns for every case, solved by ``scipy.optimize.least_squares``
on the plant's own rotational dynamics.

Stability (open loop, rotor speeds held): eigenvalues of the reduced model
linearised by autodiff, restricted to the 5-dimensional tangent space of
|n| = 1 (the direction of n itself is a conserved norm with eigenvalue 0).
"asymptotically stable" if every real part < -tol, "unstable" if any
> +tol, otherwise "marginally stable" (linearisation has a centre: bounded,
periodic roll and pitch as in the paper's Fig. 12; nonlinear terms decide).
``stable`` is True unless the linearisation is unstable.
"""

import copy
import dataclasses as dc
import math
from typing import List, Optional

import numpy as np

from . import cache, dynamics
from .config import KeyedCache, dataclass_key
from .failure_cases import FailureCase
from .params import VehicleParams
from .plant import RotorLossQuadrotor
from .reduced_attitude import linearize_reduced_attitude

STABILITY_TOL = 1e-6  # [1/s] real-part band treated as zero
RESIDUAL_TOL = 1e-9  # acceptance of a root (scaled residual)
# Lambda grid of the sweep [-]: above ~1.2 the rotors exceed the default
# Omega_max (1000 rad/s) and n_z tends to 0; such points are marked infeasible.
DEFAULT_LAMBDAS = np.round(np.linspace(0.30, 1.25, 39), 4)
_EQUILIBRIA = KeyedCache(512)  # (rotors, vehicle, lambda) -> Equilibrium


@dc.dataclass
class Equilibrium:
    """One relaxed-hover equilibrium."""

    case: FailureCase
    lam: Optional[float]  # speed ratio of the constrained rotor (None if unused)
    n: np.ndarray  # world vertical in B, unit (3,)
    omega_body: np.ndarray  # body rates w_B [rad/s] (3,)
    rotor_speeds: np.ndarray  # [rad/s] (4,)
    residual: float  # max scaled residual of eqs. (7)-(9)
    eigenvalues: np.ndarray = dc.field(default=None)  # tangent-space, open loop [1/s]
    stability: str = ""

    @property
    def omega_norm(self) -> float:
        return float(np.linalg.norm(self.omega_body))

    def within_limits(self, vp: VehicleParams) -> bool:
        """True if every rotor speed is within [0, Omega_max]."""
        return bool(np.all(self.rotor_speeds <= vp.max_rotor_speed + 1e-9))

    @property
    def stable(self) -> bool:
        return self.stability != "unstable"

    def to_dict(self) -> dict:
        return {
            "failed": list(self.case.failed),
            "lambda": self.lam,
            "n": self.n.tolist(),
            "omega_body": self.omega_body.tolist(),
            "rotor_speeds": self.rotor_speeds.tolist(),
            "omega_norm": self.omega_norm,
            "stable": self.stable,
            "stability": self.stability,
            "eigenvalues_real_max": float(np.max(self.eigenvalues.real)),
            "residual": self.residual,
        }


class NoEquilibrium(ValueError):
    """No relaxed hover exists for this case under the stated constraints."""


def _residuals(z, case, pattern, vp, geo):
    w = z[:3].tolist()
    Om = (z[3] * pattern).tolist()
    h = case.health.tolist()
    wd = dynamics.body_rate_derivatives(w, Om, h, vp, geo)
    T, _, _ = dynamics.rotor_wrench(Om, h, vp, geo)
    nz = abs(w[2]) / max(math.sqrt(w[0] ** 2 + w[1] ** 2 + w[2] ** 2), 1e-12)
    mg = vp.mass * vp.gravity
    # Scale: angular accelerations by a typical 100 rad/s^2, force by weight.
    return [wd[0] / 100.0, wd[1] / 100.0, wd[2] / 100.0, (T * nz - mg) / mg]


def _solve(case, lam, vp, geo, guesses):
    pattern = case.speed_pattern(lam)
    best = None
    for z0 in guesses:
        from scipy.optimize import least_squares  # here: the import costs 0.4 s
        sol = least_squares(_residuals, z0, args=(case, pattern, vp, geo),
                            bounds=([-np.inf] * 3 + [1.0], [np.inf] * 4),
                            xtol=1e-15, ftol=1e-15, gtol=1e-15, max_nfev=400)
        res = float(np.max(np.abs(sol.fun)))
        if abs(sol.x[2]) < 1e-6:  # r = 0 is no relaxed hover (n_z undefined)
            continue
        if best is None or res < best[1]:
            best = (sol.x, res)
        if res < RESIDUAL_TOL:
            break
    return best


def _initial_guesses(vp, prev=None):
    Oh = vp.hover_rotor_speed()
    out = [] if prev is None else [prev]
    for r0 in (20.0, -20.0, 40.0, -40.0):
        for p0, q0 in ((0.0, 0.0), (5.0, 5.0), (-5.0, 5.0), (5.0, -5.0), (-5.0, -5.0)):
            for scale in (1.3, 2.0):
                out.append(np.array([p0, q0, r0, scale * Oh]))
    return out


def solve_equilibrium(failed, vehicle: VehicleParams | None = None, lam: Optional[float] = None,
                      _guess=None) -> Equilibrium:
    """The relaxed hover of a failure case.

    Args:
      failed: lost rotors (iterable of 1-4, or "2,4").
      lam: speed ratio of the constrained rotor, for one lost or two adjacent
        lost rotors; None picks the lambda of minimum |w| (the paper's choice).
    Raises:
      ValueError for a bad rotor set or lambda; NoEquilibrium if none is found.

    Solved once per process for each (rotors, vehicle, lambda) and returned as
    a copy: every FLY root starts at the relaxed hover (a mover mission made
    192 calls, 1.8 s in all).  Each solve of a one-rotor case also
    linearises Python systems that pydrake 1.51 never frees, about 5 MB
    (``benchmarks/bench_memory.py``).  A warm start ``_guess`` (the lambda
    sweep's) is solved afresh.
    """
    vp = vehicle or VehicleParams()
    case = failed if isinstance(failed, FailureCase) else FailureCase.of(failed)
    if _guess is not None or not (lam is None or (isinstance(lam, (int, float))
                                                  and math.isfinite(lam))):
        return _solve_equilibrium(case, vp, lam, _guess)  # (a bad lambda raises there)
    key = (case.failed, dataclass_key(vp), None if lam is None else float(lam))
    # Behind the per-process cache, the persistent one (rotorloss_drake.cache):
    # a one-rotor minimum-rate solve (its lambda sweep) costs ~0.7 s per process.
    return copy.deepcopy(_EQUILIBRIA.get(key, lambda: cache.fetch(
        "equilibrium", key, lambda: _solve_equilibrium(case, copy.deepcopy(vp), lam, None),
        types=(Equilibrium, FailureCase))))


def _solve_equilibrium(case: FailureCase, vp: VehicleParams, lam, _guess) -> Equilibrium:
    if case.kind == "none":
        raise ValueError("no rotor lost: the four-rotor hover is static (w = 0), "
                         "not a relaxed hover; give --failed with 1-3 rotors")
    if case.needs_lambda:
        if lam is None:
            return minimum_rate_equilibrium(case, vp)
        if not (isinstance(lam, (int, float)) and math.isfinite(lam) and lam > 0):
            raise ValueError(f"lambda = {lam!r}: must be a finite number in (0, inf)")
    elif lam is not None:
        raise ValueError(f"lambda is not used for the {case.kind.replace('_', ' ')} case "
                         f"(rotors {case.label()} lost); leave it out")
    geo = dynamics.RotorGeometry(vp)
    best = _solve(case, lam, vp, geo, _initial_guesses(vp, _guess))
    if best is None or best[1] > RESIDUAL_TOL:
        at = f" at lambda = {lam:g}" if lam is not None else ""
        why = f" (best scaled residual {best[1]:.1e})" if best else ""
        raise NoEquilibrium(f"no relaxed hover found for rotors {case.label()} lost{at}{why}")
    z, res = best
    w = z[:3]
    n = w / np.linalg.norm(w) * np.sign(w[2])
    eq = Equilibrium(case=case, lam=None if lam is None else float(lam), n=n, omega_body=w,
                     rotor_speeds=z[3] * case.speed_pattern(lam), residual=res)
    _classify(eq, vp)
    return eq


def _classify(eq: Equilibrium, vp: VehicleParams) -> None:
    A, _ = linearize_reduced_attitude(vp, eq.case.health, eq.n, eq.omega_body,
                                      eq.rotor_speeds, tol=1e-5)
    # Orthonormal basis of the tangent space {dn . n = 0} x R^3.
    U, _, _ = np.linalg.svd(eq.n.reshape(3, 1))
    P = np.zeros((6, 5))
    P[0:3, 0:2] = U[:, 1:3]
    P[3:6, 2:5] = np.eye(3)
    eig = np.linalg.eigvals(P.T @ A @ P)
    eq.eigenvalues = eig
    mr = float(np.max(eig.real))
    if mr > STABILITY_TOL:
        eq.stability = "unstable"
    elif mr < -STABILITY_TOL:
        eq.stability = "asymptotically stable"
    else:
        eq.stability = "marginally stable"


def sweep_lambda(failed, vehicle: VehicleParams | None = None, lambdas=None,
                 progress=None) -> List[dict]:
    """|w| of the relaxed hover over lambda (Figs. 9-11); None where none exists.

    Returns a list of {lambda, omega_norm, n, omega_body, rotor_speeds,
    within_limits}.  ``progress(i, n)`` is called per lambda.
    """
    vp = vehicle or VehicleParams()
    case = failed if isinstance(failed, FailureCase) else FailureCase.of(failed)
    if not case.needs_lambda:
        raise ValueError(f"the lambda sweep needs one lost rotor or two adjacent lost rotors; "
                         f"rotors {case.label()} lost has no free speed ratio")
    lambdas = DEFAULT_LAMBDAS if lambdas is None else lambdas
    out, guess = [], None
    for i, lam in enumerate(lambdas):
        if progress:
            progress(i + 1, len(lambdas))
        try:
            eq = solve_equilibrium(case, vp, float(lam), _guess=guess)
            pattern = case.speed_pattern(float(lam))
            ref = eq.rotor_speeds[pattern == 1.0][0]  # Omega_ref of the solved point
            guess = np.concatenate([eq.omega_body, [ref]])
            out.append({"lambda": float(lam), "omega_norm": eq.omega_norm, "n": eq.n.tolist(),
                        "omega_body": eq.omega_body.tolist(),
                        "rotor_speeds": eq.rotor_speeds.tolist(),
                        "within_limits": eq.within_limits(vp)})
        except NoEquilibrium:
            out.append({"lambda": float(lam), "omega_norm": None, "n": None,
                        "omega_body": None, "rotor_speeds": None, "within_limits": False})
    return out


def minimum_rate_equilibrium(failed, vehicle: VehicleParams | None = None,
                             lambdas=None) -> Equilibrium:
    """The equilibrium of minimum |w| over lambda (paper: lambda = 0.82, 18.60 rad/s),
    among those whose rotor speeds are within the limit Omega_max."""
    vp = vehicle or VehicleParams()
    case = failed if isinstance(failed, FailureCase) else FailureCase.of(failed)
    sweep = sweep_lambda(case, vp, lambdas)
    ok = [s for s in sweep if s["within_limits"]]
    if not ok:
        raise NoEquilibrium(f"no relaxed hover within the rotor limit found for rotors "
                            f"{case.label()} lost at any lambda in "
                            f"[{sweep[0]['lambda']:g}, {sweep[-1]['lambda']:g}]")
    i = int(np.argmin([s["omega_norm"] for s in ok]))
    lo = ok[max(i - 1, 0)]["lambda"]
    hi = ok[min(i + 1, len(ok) - 1)]["lambda"]

    def f(lam):
        try:
            return solve_equilibrium(case, vp, float(lam)).omega_norm
        except NoEquilibrium:
            return 1e9

    if hi > lo:
        from scipy.optimize import minimize_scalar
        lam = float(minimize_scalar(f, bounds=(lo, hi), method="bounded",
                                    options={"xatol": 1e-5}).x)
    else:
        lam = ok[i]["lambda"]
    return solve_equilibrium(case, vp, lam)


def equilibrium_state(eq: Equilibrium, position=(0.0, 0.0, 3.0),
                      vehicle: VehicleParams | None = None) -> np.ndarray:
    """A full 17-state of the plant at this relaxed hover, with the attitude
    that puts the world vertical at ``eq.n`` in B.

    The thrust is tilted from the vertical and precesses with the body at
    ``Omega_p = w . n`` about the vertical, so its horizontal part
    ``a_h = g tan(tilt)`` moves the vehicle on a circle of radius
    ``a_h / Omega_p^2`` about ``position``; the state starts on that circle
    with its tangential velocity (translational drag neglected), so the
    vehicle does not drift off from the start.
    """
    vp = vehicle or VehicleParams()
    n = eq.n
    # Rotation R_WB with R_WB^T e3 = n: rotate n onto e3 about n x e3.
    axis = np.cross(n, [0.0, 0.0, 1.0])
    s = np.linalg.norm(axis)
    angle = math.atan2(s, n[2])
    if s < 1e-12:
        quat = np.array([1.0, 0.0, 0.0, 0.0])
    else:
        axis_B = axis / s  # rotation of B into W, axis expressed in B (= in W)
        quat = np.concatenate([[math.cos(angle / 2)], math.sin(angle / 2) * axis_B])
    R = np.array(dynamics.rotation_matrix(quat.tolist()))
    thrust_dir = R[:, 2]  # z_B in W
    h = np.array([thrust_dir[0], thrust_dir[1], 0.0])
    a_h = vp.gravity * np.linalg.norm(h) / thrust_dir[2]
    Om_p = float(eq.omega_body @ eq.n)
    p = np.asarray(position, dtype=float)
    v = np.zeros(3)
    if np.linalg.norm(h) > 1e-12 and abs(Om_p) > 1e-9:
        h_hat = h / np.linalg.norm(h)
        rho = a_h / Om_p ** 2
        p = p - rho * h_hat
        v = -rho * Om_p * np.cross([0.0, 0.0, 1.0], h_hat)
    return np.concatenate([p, v, quat, eq.omega_body, eq.rotor_speeds])


def verify_with_plant(eq: Equilibrium, vehicle: VehicleParams | None = None) -> dict:
    """Evaluate the full plant at the equilibrium: w_dot, n_dot, vertical accel.

    Returns the norms |w_dot| [rad/s^2], |n_dot| [1/s] (n_dot from the plant's
    quaternion rate) and the vertical acceleration [m/s^2].
    """

    vp = vehicle or VehicleParams()
    plant = RotorLossQuadrotor(vp)
    ctx = plant.CreateDefaultContext()
    x = equilibrium_state(eq)
    ctx.SetContinuousState(x)
    plant.get_rotor_speed_command_input_port().FixValue(ctx, eq.rotor_speeds)
    plant.get_rotor_health_input_port().FixValue(ctx, eq.case.health)
    xd = plant.EvalTimeDerivatives(ctx).CopyToVector()
    q = x[dynamics.QUAT]
    qd = xd[dynamics.QUAT]
    h = 1e-7
    n_p = np.array(dynamics.vertical_in_body((q + h * qd).tolist()))
    n_m = np.array(dynamics.vertical_in_body((q - h * qd).tolist()))
    return {
        "n_in_body": dynamics.vertical_in_body(q.tolist()),
        "omega_dot_norm": float(np.linalg.norm(xd[dynamics.RATES])),
        "n_dot_norm": float(np.linalg.norm((n_p - n_m) / (2 * h))),
        "vertical_accel": float(xd[dynamics.VEL][2]),
        "rotor_accel_norm": float(np.linalg.norm(xd[dynamics.ROTORS])),
    }
