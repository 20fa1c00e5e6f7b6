"""States sampled in a set and flown: in the polynomial model, the true
reduced loop (batched RK4) and the full closed loop (see the package doc)."""

from __future__ import annotations

import math
from typing import Tuple

import numpy as np

from .. import dynamics
from ..config import Config
from .model import ClosedLoopModel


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


def quadratic_form(S, X):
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
    VT = quadratic_form(S, np.nan_to_num(XT, nan=1e6))
    return is_converged(quadratic_form(S, X0), VT, level)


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
        from ..planning.flyer import ClosedLoopFlyer
        self.model = model
        self.flyer = ClosedLoopFlyer(config, model.case.failed, altitude)
        self.base = self.flyer.hover_node((0.0, 0.0)).x
        self.k_int = self.flyer.h.designs[model.case.failed].final.K_i.shape[1]

    def fly(self, x: np.ndarray, duration: float):
        """(crashed, reduced error at the end (n,)) of a flight from error x."""
        from ..builders import set_initial_conditions
        from ..control.detector import FailureDetector
        from ..run import advance, ground_contact
        fl, h, ctx = self.flyer, self.flyer.h, self.flyer.ctx
        x17 = plant_state(self.model, x, self.base)
        ctx.SetTime(0.0)
        set_initial_conditions(fl.diagram, h, ctx, x17, goal=(0.0, 0.0, fl.altitude),
                               filt=self.base[0:6])
        if fl.failed:
            h.detector.set_detected(h.detector.GetMyContextFromRoot(ctx),
                                    self.model.case.health, FailureDetector.NEVER)
        failed = self.model.case.failed
        c = dict(zip(self.model.coordinates, x))
        if self.k_int:
            h.set_attitude_integral(ctx, failed, [c[f"z_{i}"] for i in range(self.k_int)])
        fl._log.Clear()
        flight = advance(fl.sim, h, duration, [ground_contact()], log=fl._log)
        z = h.attitude_integral(ctx, failed) if self.k_int else ()
        return flight.reason == "ground contact", reduced_error(self.model, flight.x_end, z)
