"""The trimmed cruise state: straight, level flight at constant velocity.

With the plant's translational dynamics (eq. 5, :func:`dynamics.plant_derivatives`)
``v_dot = R_WB e3 T / m - b * v - g e3``, constant velocity ``v`` needs the
thrust vector ``R_WB e3 T = m (g e3 + b * v)``: the body tilts into the
direction of travel just enough for the thrust to carry the weight and the
linear drag.  Four equal rotor speeds give zero moments (symmetric arms,
spins that cancel), so with zero body rates the state is an exact
equilibrium of the open-loop plant in uniform motion.  The heading of the
body (yaw) is free; it is the controller's ``yaw_desired``.
"""

import math

import numpy as np

from ..params import VehicleParams


def _quat_multiply(a, b):
    w1, x1, y1, z1 = a
    w2, x2, y2, z2 = b
    return [w1 * w2 - x1 * x2 - y1 * y2 - z1 * z2,
            w1 * x2 + x1 * w2 + y1 * z2 - z1 * y2,
            w1 * y2 - x1 * z2 + y1 * w2 + z1 * x2,
            w1 * z2 + x1 * y2 - y1 * x2 + z1 * w2]


def cruise_state(vehicle: VehicleParams, position, speed: float, heading: float,
                 yaw: float = 0.0) -> np.ndarray:
    """Plant state (17) cruising at ``speed`` [m/s] along ``heading`` [rad]
    (in W from +x toward +y, level), at ``position`` [m], body yaw ``yaw`` [rad].

    Raises ValueError if the trim thrust needs a rotor faster than
    ``vehicle.max_rotor_speed``.
    """
    v = np.array([speed * math.cos(heading), speed * math.sin(heading), 0.0])
    f = np.asarray(vehicle.b_drag, dtype=float) * v + np.array([0.0, 0.0, vehicle.gravity])
    thrust = vehicle.mass * float(np.linalg.norm(f))  # [N]
    n = f / np.linalg.norm(f)  # thrust direction in W
    # The tilt in the yaw-rotated frame: the shortest rotation from e3 to n.
    c, s = math.cos(-yaw), math.sin(-yaw)
    nb = np.array([c * n[0] - s * n[1], s * n[0] + c * n[1], n[2]])
    axis = np.array([-nb[1], nb[0], 0.0])  # e3 x nb
    sin_a = float(np.linalg.norm(axis))
    angle = math.atan2(sin_a, nb[2])
    tilt = [1.0, 0.0, 0.0, 0.0] if sin_a < 1e-15 else \
        [math.cos(angle / 2)] + (math.sin(angle / 2) * axis / sin_a).tolist()
    q = _quat_multiply([math.cos(yaw / 2), 0.0, 0.0, math.sin(yaw / 2)], tilt)
    omega = math.sqrt(thrust / (4.0 * vehicle.k_thrust))  # [rad/s] each rotor
    if omega > vehicle.max_rotor_speed:
        raise ValueError(f"cruise at {speed:g} m/s needs rotors at {omega:.0f} rad/s, above "
                         f"vehicle.max_rotor_speed = {vehicle.max_rotor_speed:g} rad/s")
    return np.concatenate([np.asarray(position, dtype=float), v, q, np.zeros(3),
                           np.full(4, omega)])
