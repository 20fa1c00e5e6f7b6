"""Meshcat paths, colours and sizes (:class:`VisualStyle`) shared by the
vehicle, the scene and the replays."""

from __future__ import annotations

import dataclasses as dc
import math
from typing import List, Optional

import numpy as np
from pydrake.geometry import Rgba

PREFIX = "/rotorloss"
VEHICLE_PATH = PREFIX + "/vehicle"
TRAIL_PATH = PREFIX + "/trail"
WORLD_PATH = PREFIX + "/world"
PLAN_PATH = PREFIX + "/plan"
DELTA_BALL_PATH = PLAN_PATH + "/delta_ball"

# [s] added to every time_in_recording, so a publish at t = k / fps lands in
# frame k despite rounding (Meshcat floors time * fps to the frame number).
_RECORD_EPS = 1e-6


def _rgba(*v):
    return dc.field(default_factory=lambda: list(v))


@dc.dataclass
class VisualStyle:
    """Colours (r, g, b, a in [0, 1]), sizes [m] and rates of the drawing."""

    # Vehicle colours.  The body and pillar colours are what the browser test
    # looks for in a screenshot: keep them distinct from everything else.
    body_rgba: List[float] = _rgba(1.0, 0.45, 0.0, 1.0)  # orange
    nose_rgba: List[float] = _rgba(1.0, 1.0, 1.0, 1.0)  # marks +x_B (rotor 1)
    arm_rgba: List[float] = _rgba(0.15, 0.15, 0.15, 1.0)
    motor_rgba: List[float] = _rgba(0.1, 0.1, 0.1, 1.0)
    blade_rgba: List[float] = _rgba(0.1, 0.1, 0.1, 1.0)
    disc_ccw_rgba: List[float] = _rgba(0.2, 0.5, 1.0, 0.55)  # spin +1 (CCW from above)
    disc_cw_rgba: List[float] = _rgba(1.0, 0.85, 0.1, 0.55)  # spin -1 (CW from above)
    lost_rgba: List[float] = _rgba(1.0, 0.0, 0.0, 1.0)  # a lost rotor's disc
    trail_rgba: List[float] = _rgba(0.2, 0.2, 0.85, 1.0)
    # World and plan colours.
    ground_rgba: List[float] = _rgba(0.86, 0.86, 0.83, 1.0)
    grid_rgba: List[float] = _rgba(0.68, 0.68, 0.66, 1.0)
    bounds_rgba: List[float] = _rgba(0.45, 0.45, 0.45, 1.0)
    pillar_rgba: List[float] = _rgba(0.35, 0.45, 0.38, 1.0)  # dark grey-green
    box_rgba: List[float] = _rgba(0.55, 0.42, 0.30, 1.0)  # rack brown
    start_rgba: List[float] = _rgba(0.2, 0.4, 1.0, 1.0)
    goal_rgba: List[float] = _rgba(0.1, 0.85, 0.2, 1.0)
    tree_rgba: List[float] = _rgba(0.9, 0.1, 0.9, 1.0)  # magenta
    path_rgba: List[float] = _rgba(0.0, 0.65, 0.0, 1.0)  # green
    delta_ball_rgba: List[float] = _rgba(1.0, 0.85, 0.1, 0.3)  # translucent yellow

    # Vehicle sizes [m] (before vehicle_scale).  The arms and rotor positions
    # come from VehicleParams.
    # Visual magnification of the whole vehicle [-] (e.g. 3 for a full-field view).
    vehicle_scale: float = 1.0
    body_radius: float = 0.06
    body_height: float = 0.03
    nose_radius: float = 0.015
    arm_width: float = 0.015
    arm_height: float = 0.012
    motor_radius: float = 0.012
    motor_height: float = 0.02
    # Propeller radius [m]; None: vehicle.radius - vehicle.arm_length (the
    # bounding sphere of VehicleParams is arm plus propeller).
    propeller_radius: Optional[float] = None
    disc_thickness: float = 0.004
    blade_width: float = 0.012
    blade_thickness: float = 0.004
    # Spin arrow: radius as a fraction of the propeller radius [-], arc [rad].
    arrow_radius_fraction: float = 0.7
    arrow_arc: float = 1.5 * math.pi
    # Visual blade rate at the hover rotor speed [rad/s] (the real rate,
    # ~437 rad/s, would alias); it scales with the actual rotor speed, capped
    # at spin_rate_max [rad/s] (below 90 deg per frame at 30 fps for a
    # two-blade bar).
    spin_rate_at_hover: float = 4.0
    spin_rate_max: float = 10.0
    # Longest time step integrated into the blade angle at once [s].
    max_spin_step: float = 0.2

    # Trail: points per chunk [-], cap on the points kept [-], line width [px].
    trail_chunk_points: int = 30
    trail_max_points: int = 9000
    trail_line_width: float = 2.0

    # World: ground slab thickness [m], grid spacing [m], markers [m].
    ground_thickness: float = 0.02
    grid_spacing: float = 1.0
    start_marker_radius: float = 0.3
    goal_radius: float = 0.2
    marker_thickness: float = 0.01
    # Plan: tree line width [px]; tree edges decimated to at most this many
    # points [-]; the path's tube and waypoint-ball radii [m].
    tree_line_width: float = 1.0
    tree_max_points_per_edge: int = 20
    path_tube_radius: float = 0.04
    waypoint_radius: float = 0.08
    # Lighting of a drawn world: point lights this far above the workspace
    # top [m]; spot and ambient intensities [-] (Meshcat's page sets 30, 0.3).
    light_height: float = 4.0
    # Camera of a drawn world: vertical field of view [deg], aspect [-].
    camera_fov: float = 35.0
    camera_aspect: float = 4.0 / 3.0
    spot_intensity: float = 10.0
    ambient_intensity: float = 1.0


def _color(v) -> Rgba:
    return Rgba(*[float(c) for c in v])


def _darker(v, f=0.6) -> Rgba:
    return Rgba(v[0] * f, v[1] * f, v[2] * f, 1.0)


def _as_xyz(a, altitude=None) -> np.ndarray:
    """(N, 2|3|4) rows -> (N, 3): 4 columns are (t, x, y, z) (a planner edge),
    2 columns are (x, y) at ``altitude``."""
    a = np.atleast_2d(np.asarray(a, dtype=float))
    if a.shape[1] == 4:
        return a[:, 1:4]
    if a.shape[1] == 3:
        return a
    if a.shape[1] == 2:
        if altitude is None:
            raise ValueError("planar points (x, y) need an altitude [m] to be drawn")
        return np.column_stack([a, np.full(len(a), float(altitude))])
    raise ValueError(f"points of shape {a.shape}: need (N, 2), (N, 3) or (N, 4) rows")
