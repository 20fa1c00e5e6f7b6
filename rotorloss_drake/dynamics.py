"""The one source of the vehicle's dynamics, eqs. (2)-(5) of the paper.

Every function here is scalar-generic: it works on Python lists of ``float``,
``AutoDiffXd`` or ``symbolic.Expression``, so the plant, the reduced-attitude
model, the equilibrium solver and every linearisation share one set of
equations; and on lists of numpy arrays (N,), one entry per vehicle of
a batch (:mod:`rotorloss_drake.batch`).

Conventions (VEHICLE.md): rotor i sits at azimuth ``a_i`` on the arm, spins
with sign ``s_i`` about +z_B, produces thrust ``h_i k O_i^2`` along +z_B and
reaction torque ``-s_i h_i d O_i^2`` about z_B, where ``h_i`` is its
health in [0, 1] (0 = propeller lost).

State layout of the full plant (17): ``p_W (3) [m], v_W (3) [m/s],
q_WB (4, w x y z, unnormalised allowed), w_B (3) [rad/s], Omega (4) [rad/s]``.
"""

from __future__ import annotations

import math

import numpy as np

from .params import VehicleParams

# Index slices into the plant state.
POS = slice(0, 3)
VEL = slice(3, 6)
QUAT = slice(6, 10)
RATES = slice(10, 13)
ROTORS = slice(13, 17)
STATE_SIZE = 17


def _is_float(x) -> bool:
    return isinstance(x, float)


def smax(a, b):
    """max() for float, AutoDiffXd, Expression and arrays of a batch."""
    if _is_float(a) and _is_float(b):
        return a if a > b else b
    if isinstance(a, np.ndarray) or isinstance(b, np.ndarray):
        return np.maximum(a, b)
    import pydrake.math as pm
    return pm.max(a, b)


def smin(a, b):
    """min() for float, AutoDiffXd, Expression and arrays of a batch."""
    if _is_float(a) and _is_float(b):
        return a if a < b else b
    if isinstance(a, np.ndarray) or isinstance(b, np.ndarray):
        return np.minimum(a, b)
    import pydrake.math as pm
    return pm.min(a, b)


def is_spinning(health) -> float:
    """1.0 if a rotor of this health still spins (health > 0), else 0.0.

    A lost rotor (health 0) has no propeller: its motor target is zero.  The
    derivative with respect to health is zero (the indicator is piecewise
    constant), which is what linearisation about a fixed failure case needs.
    """
    if isinstance(health, np.ndarray):
        return (health > 0.0).astype(float)
    if hasattr(health, "value") and not _is_float(health):
        return 1.0 if health.value() > 0.0 else 0.0
    if _is_float(health) or isinstance(health, int):
        return 1.0 if health > 0.0 else 0.0
    from pydrake.symbolic import if_then_else
    return if_then_else(health > 0.0, 1.0, 0.0)


class RotorGeometry:
    """Rotor data of a vehicle pre-computed as floats: positions, spins and
    the per-rotor wrench coefficients (read once by the hot loop)."""

    def __init__(self, vp: VehicleParams):
        self.xy = vp.rotor_positions()
        self.spin = [float(s) for s in vp.rotor_spin]
        # (A batch of vehicles may carry k as an (N,) array: batch/plant.py.)
        k = vp.k_thrust if isinstance(vp.k_thrust, np.ndarray) else float(vp.k_thrust)
        d = float(vp.d_drag)
        # Per rotor, per unit h O^2: thrust k, roll moment y k, pitch moment
        # -x k, yaw moment -s d; and the spin sign s of the net rotor speed.
        self.coef = [(k, y * k, -x * k, -s * d, s) for (x, y), s in zip(self.xy, self.spin)]


def rotor_wrench(omega_rotors, health, vp: VehicleParams, geo: RotorGeometry | None = None):
    """Thrust, body moments and net rotor speed from actual rotor speeds.

    Args:
      omega_rotors: 4 actual rotor speeds Omega_i [rad/s].
      health: 4 rotor healths in [0, 1].
    Returns:
      (T [N] along +z_B, (Mx, My, Mz) [N m] in B, Omega_net [rad/s]) where
      ``Omega_net = sum_i s_i h_i Omega_i`` enters the gyroscopic term.
    """
    geo = geo or RotorGeometry(vp)
    T = Mx = My = Mz = Onet = 0.0
    for O, h, (k, yk, mxk, msd, s) in zip(omega_rotors, health, geo.coef):
        hO = h * O
        hO2 = hO * O
        T = T + k * hO2
        Mx = Mx + yk * hO2
        My = My + mxk * hO2
        Mz = Mz + msd * hO2
        Onet = Onet + s * hO
    return T, (Mx, My, Mz), Onet


def body_rate_derivatives(w, omega_rotors, health, vp: VehicleParams,
                          geo: RotorGeometry | None = None):
    """Euler's equation (2)/(4) with the gyroscopic rotor term and yaw drag.

    ``J w_dot = -w x J w - w x (Jr Omega_net e3) - gamma r e3 + M``, with J
    diagonal.  Returns (p_dot, q_dot, r_dot) [rad/s^2] in B.
    """
    _, M, Onet = rotor_wrench(omega_rotors, health, vp, geo)
    return _euler_equation(w, M, Onet, vp)


def _euler_equation(w, M, Onet, vp: VehicleParams):
    """(p_dot, q_dot, r_dot) [rad/s^2] from the body rates, the rotor moments
    M [N m] and the net rotor speed Omega_net [rad/s]."""
    Mx, My, Mz = M
    p, q, r = w[0], w[1], w[2]
    Jx, Jy, Jz, Jr = vp.Jxx, vp.Jyy, vp.Jzz, vp.Jr
    pd = ((Jy - Jz) * q * r - Jr * q * Onet + Mx) / Jx
    qd = ((Jz - Jx) * r * p + Jr * p * Onet + My) / Jy
    rd = ((Jx - Jy) * p * q - vp.gamma_yaw * r + Mz) / Jz
    return pd, qd, rd


def rotation_matrix(quat):
    """R_WB (row-major 3x3 nested list) of a quaternion (w, x, y, z).

    The quaternion need not be unit: dividing by |q|^2 makes R exactly
    orthonormal for any non-zero q, with no square root.
    """
    w, x, y, z = quat
    n2 = w * w + x * x + y * y + z * z
    s = 1.0 / n2
    return [
        [(w * w + x * x - y * y - z * z) * s, 2.0 * (x * y - w * z) * s, 2.0 * (x * z + w * y) * s],
        [2.0 * (x * y + w * z) * s, (w * w - x * x + y * y - z * z) * s, 2.0 * (y * z - w * x) * s],
        [2.0 * (x * z - w * y) * s, 2.0 * (y * z + w * x) * s, (w * w - x * x - y * y + z * z) * s],
    ]


def quaternion_derivative(quat, w, c_stab: float):
    """q_dot = 1/2 q (x) (0, w_B) - c (|q|^2 - 1) q, body rates w_B [rad/s]."""
    qw, qx, qy, qz = quat
    p, q, r = w
    n2 = qw * qw + qx * qx + qy * qy + qz * qz
    e = c_stab * (n2 - 1.0)
    return [
        0.5 * (-qx * p - qy * q - qz * r) - e * qw,
        0.5 * (qw * p + qy * r - qz * q) - e * qx,
        0.5 * (qw * q + qz * p - qx * r) - e * qy,
        0.5 * (qw * r + qx * q - qy * p) - e * qz,
    ]


def motor_derivatives(omega_rotors, omega_cmd, health, vp: VehicleParams):
    """First-order motor lag towards the saturated command [rad/s^2].

    A lost rotor (health 0) spins down towards zero whatever it is commanded.
    """
    tau, top = vp.motor_time_constant, vp.max_rotor_speed
    if type(omega_cmd[0]) is float and type(health[0]) is float:
        # Plain-float fast path (the simulation's hot loop, whose ports give
        # lists of floats); same equations.
        return [((min(max(c, 0.0), top) if h > 0.0 else 0.0) - o) / tau
                for c, h, o in zip(omega_cmd, health, omega_rotors)]
    out = []
    for i in range(4):
        target = smin(smax(omega_cmd[i], 0.0), top) * is_spinning(health[i])
        out.append((target - omega_rotors[i]) / tau)
    return out


def plant_derivatives(x, omega_cmd, health, vp: VehicleParams,
                      geo: RotorGeometry | None = None):
    """Time derivative of the full 17-state plant (list in, list out).

    Translational dynamics (2)/(5): ``v_dot = -g e3 - b * v + R_WB e3 T / m``
    with the drag b per world axis.
    """
    geo = geo or RotorGeometry(vp)
    v = x[3:6]
    quat = x[6:10]
    w = x[10:13]
    Om = x[13:17]
    T, M, Onet = rotor_wrench(Om, health, vp, geo)
    # The thrust axis R_WB e3 (third column of rotation_matrix), / |q|^2.
    qw, qx, qy, qz = quat
    a = T / (vp.mass * (qw * qw + qx * qx + qy * qy + qz * qz))
    b = vp.b_drag
    vdot = [
        2.0 * (qx * qz + qw * qy) * a - b[0] * v[0],
        2.0 * (qy * qz - qw * qx) * a - b[1] * v[1],
        (qw * qw - qx * qx - qy * qy + qz * qz) * a - b[2] * v[2] - vp.gravity,
    ]
    qdot = quaternion_derivative(quat, w, vp.quaternion_stabilization)
    wdot = _euler_equation(w, M, Onet, vp)
    Odot = motor_derivatives(Om, omega_cmd, health, vp)
    return list(v) + vdot + qdot + list(wdot) + Odot


def specific_force(x, health, vp: VehicleParams, geo: RotorGeometry | None = None):
    """What an accelerometer at the centre of mass measures: the
    non-gravitational acceleration in B [m/s^2], ``f_B = e3 T / m - R_WB^T (b * v_W)``
    (b: the drag per unit velocity [1/s], per world axis)
    (thrust and translational drag; the same terms as ``plant_derivatives``)."""
    geo = geo or RotorGeometry(vp)
    T, _, _ = rotor_wrench(x[13:17], health, vp, geo)
    R = rotation_matrix(x[6:10])
    b = vp.b_drag
    d = [b[0] * x[3], b[1] * x[4], b[2] * x[5]]
    return [-(R[0][0] * d[0] + R[1][0] * d[1] + R[2][0] * d[2]),
            -(R[0][1] * d[0] + R[1][1] * d[1] + R[2][1] * d[2]),
            T / vp.mass - (R[0][2] * d[0] + R[1][2] * d[1] + R[2][2] * d[2])]


def reduced_attitude_derivatives(n, w, omega_rotors, health, vp: VehicleParams,
                                 geo: RotorGeometry | None = None):
    """Reduced-attitude dynamics (6) and (4): ``n_dot = -w x n``, w_dot.

    ``n`` is a world-fixed unit vector (the vertical e3_W, or the desired
    thrust direction) expressed in B.  Returns 6 derivatives.
    """
    p, q, r = w
    nx, ny, nz = n
    ndot = [-(q * nz - r * ny), -(r * nx - p * nz), -(p * ny - q * nx)]
    return ndot + list(body_rate_derivatives(w, omega_rotors, health, vp, geo))


def hover_state(vp: VehicleParams, position=(0.0, 0.0, 0.0)):
    """Level, at-rest state with four rotors at hover speed (list of 17 floats)."""
    Oh = vp.hover_rotor_speed()
    return list(position) + [0.0, 0.0, 0.0] + [1.0, 0.0, 0.0, 0.0] + [0.0] * 3 + [Oh] * 4


def vertical_in_body(quat):
    """n = e3_W expressed in B: the third row of R_WB (list of 3)."""
    R = rotation_matrix(quat)
    return [R[2][0], R[2][1], R[2][2]]


def euler_angles(quat):
    """Roll, pitch, yaw [rad] (Z-Y-X convention) of a quaternion; for plots only."""
    R = rotation_matrix(quat)
    roll = math.atan2(R[2][1], R[2][2])
    pitch = math.asin(max(-1.0, min(1.0, -R[2][0])))
    yaw = math.atan2(R[1][0], R[0][0])
    return roll, pitch, yaw
