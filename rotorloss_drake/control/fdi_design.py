"""The residual detector's design, pure numpy: the effectiveness threshold
h*, the regression rows and their noise, the estimate's standard deviation
at hover, the decision threshold from the false-alarm budget, and the
decision rule (:mod:`rotorloss_drake.control.fdi` flies them)."""

from __future__ import annotations

import math
from statistics import NormalDist

import numpy as np

from .. import dynamics
from ..params import VehicleParams


def h_star(vp: VehicleParams, margin: float) -> float:
    """The effectiveness below which a rotor cannot carry its hover share
    f_hover = m g / 4 with ``margin`` x f_hover of headroom left:
    ``h* = (1 + margin) f_hover / (k O_max^2)`` [-] (capped at 1)."""
    f_hover = vp.mass * vp.gravity / 4.0
    return min(1.0, (1.0 + margin) * f_hover / (vp.k_thrust * vp.max_rotor_speed ** 2))


def regressor(w, om2, om, vp: VehicleParams, geo):
    """(4, 4): per rotor (column), its moment about x, y, z [N m] and thrust
    [N] per unit effectiveness at rates ``w`` and speeds ``om`` (om2 = om^2)."""
    A = np.empty((4, 4))
    p, q, _ = w
    for i, (k, yk, mxk, msd, s) in enumerate(geo.coef):
        A[0, i] = yk * om2[i] - vp.Jr * q * s * om[i]
        A[1, i] = mxk * om2[i] + vp.Jr * p * s * om[i]
        A[2, i] = msd * om2[i]
        A[3, i] = k * om2[i]
    return A


def row_variances(vp: VehicleParams, gyro_std: float, accel_std: float, dt: float):
    """Variances of the four residual rows per sample (moment rows in
    (N m s)^2 from the gyro difference, the thrust row in (N s)^2)."""
    J = (vp.Jxx, vp.Jyy, vp.Jzz)
    floor = 1e-12
    v = [2.0 * (J[i] * gyro_std) ** 2 + floor for i in range(3)]
    v.append((vp.mass * accel_std * dt) ** 2 + floor)
    return np.array(v)


def estimate_sigma(vp: VehicleParams, gyro_std: float, accel_std: float, dt: float,
                   tau: float) -> float:
    """Standard deviation of a rotor's effectiveness estimate at hover [-]
    (the largest over the four), for the filter of :class:`ResidualDetector`
    driven by white gyro noise ``gyro_std`` [rad/s] and accelerometer noise
    ``accel_std`` [m/s^2] per sample of ``dt`` [s].  Exact for the linear
    filter at the fixed hover regressor: the estimate error is
    ``P^-1 sum_k lam^(n-k) A^T W e_k``, with e_k the row noise (the gyro
    enters as a difference of successive samples)."""
    geo = dynamics.RotorGeometry(vp)
    oh = vp.hover_rotor_speed()
    A = regressor((0.0, 0.0, 0.0), [oh * oh] * 4, [oh] * 4, vp, geo)
    A = A * np.array([dt, dt, dt, dt])[:, None]
    var = row_variances(vp, gyro_std, accel_std, dt)
    W = np.diag(1.0 / var)
    lam = math.exp(-dt / tau)
    n = int(8 * tau / dt) + 2
    wts = lam ** np.arange(n)[::-1]  # weight of sample k = 0..n-1 at step n-1
    P = (wts.sum()) * A.T @ W @ A
    G = np.linalg.solve(P, A.T @ W)  # (4 h, 4 rows) per unit weighted residual
    J = np.array([vp.Jxx, vp.Jyy, vp.Jzz])
    # Gyro: row r of sample k is J_r (g_k - g_{k-1}); g_j enters sample j with
    # +w_j and sample j + 1 with -w_{j+1}.
    gw = np.append(wts, 0.0) - np.insert(wts, 0, 0.0)  # coefficient of g_j, j=-1..n-1
    cov = np.zeros((4, 4))
    for r in range(3):
        cov += np.outer(G[:, r], G[:, r]) * (J[r] * gyro_std) ** 2 * np.sum(gw ** 2)
    cov += np.outer(G[:, 3], G[:, 3]) * (vp.mass * accel_std * dt) ** 2 * np.sum(wts ** 2)
    return float(np.sqrt(np.max(np.diag(cov))))


def decision_threshold(sigma: float, rate_hz: float, fp) -> tuple:
    """(threshold on the normalised estimate, z) for the false-alarm budget
    ``fp.false_alarm_rate_per_hour`` over 4 rotors sampled at ``rate_hz``."""
    p = fp.false_alarm_rate_per_hour / (3600.0 * rate_hz * 4.0)
    z = NormalDist().inv_cdf(1.0 - min(p, 0.5))
    return 1.0 - (z * sigma + fp.model_allowance), z


def decide(lost: tuple, new_faulty, suspect, allowed) -> tuple:
    """The lost set after ``new_faulty`` rotors (persistently below h*) join
    ``lost``.

    In order: the union with the ``suspect`` rotors (below h* now, not yet
    for long, or the opposite rotor of a new one, its last estimate below h*:
    a simultaneous loss seen a few samples apart), if it has a
    controller (``allowed``); the union; the new rotors alone (a revision:
    the earlier rotor was misisolated); else ``lost`` unchanged."""
    union = tuple(sorted(set(lost) | set(new_faulty)))
    wider = tuple(sorted(set(union) | set(suspect)))
    for candidate in (wider, union, tuple(sorted(new_faulty))):
        if candidate in allowed:
            return candidate
    return lost
