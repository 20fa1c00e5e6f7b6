"""The closed loop's exact symmetries, and the state a tree node holds.

The vehicle, drag, position loop and reduced-attitude loop are invariant
under translation in the plane and rotation about the vertical (the
four-rotor controller's heading set-point turns with the rotation only when
it follows the track), so a closed-loop state or flight can be moved by
(centre, yaw) exactly: :func:`transform_state`, :func:`transform_trajectory`.
"""

import dataclasses as dc
import math
from typing import Optional

import numpy as np

from .. import dynamics


@dc.dataclass
class NodeState:
    """The full state of the closed loop at a tree node."""

    x: np.ndarray  # plant state (17)
    filt: np.ndarray  # position/velocity filter state (6)
    # (center_xy, yaw) if this is the case's converged hover moved by the
    # symmetry (library flights apply), else None.
    frame: Optional[tuple] = None


def _yaw_quat(psi):
    return np.array([math.cos(psi / 2), 0.0, 0.0, math.sin(psi / 2)])


def _qmul(a, b):
    w1, x1, y1, z1 = a
    w2, x2, y2, z2 = b
    return np.array([w1 * w2 - x1 * x2 - y1 * y2 - z1 * z2, w1 * x2 + x1 * w2 + y1 * z2 - z1 * y2,
                     w1 * y2 - x1 * z2 + y1 * w2 + z1 * x2, w1 * z2 + x1 * y2 - y1 * x2 + z1 * w2])


def transform_state(x, filt, center_xy, psi):
    """Rotate a closed-loop state by ``psi`` about the vertical through the
    origin, then shift it by ``center_xy`` (x: plant 17, filt: 6)."""
    c, s = math.cos(psi), math.sin(psi)
    R = np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])
    shift = np.array([center_xy[0], center_xy[1], 0.0])
    x2 = np.array(x, dtype=float)
    x2[0:3] = R @ x[0:3] + shift
    x2[3:6] = R @ x[3:6]
    x2[6:10] = _qmul(_yaw_quat(psi), x[6:10])
    f2 = np.array(filt, dtype=float)
    f2[0:3] = R @ filt[0:3] + shift
    f2[3:6] = R @ filt[3:6]
    return x2, f2


def transform_trajectory(traj, center_xy, psi):
    """Rows (t, x, y, z) rotated by psi and shifted by center_xy."""
    c, s = math.cos(psi), math.sin(psi)
    out = traj.copy()
    out[:, 1] = c * traj[:, 1] - s * traj[:, 2] + center_xy[0]
    out[:, 2] = s * traj[:, 1] + c * traj[:, 2] + center_xy[1]
    return out


def relative_yaw(q0, q1) -> float:
    """Yaw psi with q1 = yaw(psi) * q0, from the body x axes' headings.

    Exact when q1 is q0 turned about the vertical (a converged hover)."""
    R0 = np.array(dynamics.rotation_matrix(list(q0)))
    R1 = np.array(dynamics.rotation_matrix(list(q1)))
    # Compare the horizontal projection of a body axis that is not vertical.
    a0 = R0[:, 0] if abs(R0[2, 0]) < 0.9 else R0[:, 1]
    a1 = R1[:, 0] if abs(R0[2, 0]) < 0.9 else R1[:, 1]
    return math.atan2(a1[1], a1[0]) - math.atan2(a0[1], a0[0])
