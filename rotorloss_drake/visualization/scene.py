"""The world (ground, workspace box, pillars, boxes, start and goal) and the plan
(RRT tree, path, delta-ball) in Meshcat."""

from __future__ import annotations

import numpy as np
from pydrake.geometry import Box, Cylinder, Sphere
from pydrake.math import RigidTransform, RotationMatrix

from ..geometry import box_array
from .style import (
    _RECORD_EPS,
    DELTA_BALL_PATH,
    PLAN_PATH,
    WORLD_PATH,
    VisualStyle,
    _as_xyz,
    _color,
)


def frame_world(meshcat, world, style: VisualStyle | None = None) -> None:
    """A narrow-angle camera south of the field (-y) and high above it, looking
    at its centre: the whole field, pillars seen mostly from above."""
    s = style if style is not None else VisualStyle()
    b = world.bounds
    L = max(b[1] - b[0], b[3] - b[2])
    xm, ym = 0.5 * (b[0] + b[1]), 0.5 * (b[2] + b[3])
    meshcat.SetCamera(meshcat.PerspectiveCamera(fov=s.camera_fov, aspect=s.camera_aspect,
                                                near=0.01 * L, far=20.0 * L))
    meshcat.SetCameraPose([xm, ym - 0.85 * L, b[4] + 2.3 * L], [xm, ym + 0.04 * L, b[4]])


def light_world(meshcat, world, style: VisualStyle | None = None) -> None:
    """Meshcat's lights are placed for a 1 m scene at the origin: move the
    point and spot lights over the field's centre, without distance decay, and
    raise the ambient light so that a 12 m field is evenly lit."""
    s = style if style is not None else VisualStyle()
    b = world.bounds
    xm, ym = 0.5 * (b[0] + b[1]), 0.5 * (b[2] + b[3])
    for name in ("PointLightNegativeX", "PointLightPositiveX"):
        meshcat.SetTransform(f"/Lights/{name}", RigidTransform([xm, ym, b[5] + s.light_height]))
        meshcat.SetProperty(f"/Lights/{name}/<object>", "distance", 0.0)
    meshcat.SetTransform("/Lights/SpotLight", RigidTransform([xm, ym, b[4]]))
    meshcat.SetProperty("/Lights/SpotLight/<object>", "intensity", s.spot_intensity)
    meshcat.SetProperty("/Lights/AmbientLight/<object>", "intensity", s.ambient_intensity)


def frame_points(meshcat, xyz, min_size: float = 2.0) -> None:
    """Camera looking at the bounding box of points (N, 3) [m], at least
    ``min_size`` [m] across."""
    xyz = _as_xyz(xyz)
    lo, hi = xyz.min(axis=0), xyz.max(axis=0)
    c = 0.5 * (lo + hi)
    L = max(float(np.max(hi - lo)), min_size)
    meshcat.SetCameraPose(c + L * np.array([-0.6, -1.2, 1.0]), c)


# -- world and plan -------------------------------------------------------------------
def draw_world(meshcat, world, style: VisualStyle | None = None, path: str = WORLD_PATH,
               camera: bool = True) -> None:
    """Ground (a thin slab with a grid), workspace box, pillars as cylinders
    and boxes (racks, aisle walls; turned by their yaw) of the workspace
    height, start (blue ground disc) and goal (green sphere at the flight
    altitude over a green ground disc).  Hides Meshcat's own
    grid, lights the field (:func:`light_world`); with ``camera`` frames it
    (:func:`frame_world`)."""
    s = style if style is not None else VisualStyle()
    b = [float(v) for v in world.bounds]
    dx, dy, dz = b[1] - b[0], b[3] - b[2], b[5] - b[4]
    xm, ym = 0.5 * (b[0] + b[1]), 0.5 * (b[2] + b[3])
    meshcat.Delete(path)
    meshcat.SetProperty("/Grid", "visible", False)
    light_world(meshcat, world, s)
    meshcat.SetObject(path + "/ground", Box(dx, dy, s.ground_thickness), _color(s.ground_rgba))
    meshcat.SetTransform(path + "/ground",
                         RigidTransform([xm, ym, b[4] - 0.5 * s.ground_thickness - 1e-3]))
    # Ground grid, just above the slab.
    z = b[4] + 1e-3
    xs = np.arange(b[0], b[1] + 1e-9, s.grid_spacing)
    ys = np.arange(b[2], b[3] + 1e-9, s.grid_spacing)
    start = [[x, b[2], z] for x in xs] + [[b[0], y, z] for y in ys]
    end = [[x, b[3], z] for x in xs] + [[b[1], y, z] for y in ys]
    meshcat.SetLineSegments(path + "/grid", np.array(start).T, np.array(end).T, 1.0,
                            _color(s.grid_rgba))
    # Workspace box edges.
    corners = np.array([[x, y, zz] for zz in (b[4], b[5]) for y in (b[2], b[3])
                        for x in (b[0], b[1])])
    edges = [(0, 1), (2, 3), (0, 2), (1, 3), (4, 5), (6, 7), (4, 6), (5, 7),
             (0, 4), (1, 5), (2, 6), (3, 7)]
    meshcat.SetLineSegments(path + "/bounds", corners[[e[0] for e in edges]].T,
                            corners[[e[1] for e in edges]].T, 1.0, _color(s.bounds_rgba))
    for i, (px, py, r) in enumerate(np.asarray(world.pillars, dtype=float).reshape(-1, 3)):
        p = f"{path}/pillars/{i}"
        meshcat.SetObject(p, Cylinder(float(r), dz), _color(s.pillar_rgba))
        meshcat.SetTransform(p, RigidTransform([float(px), float(py), b[4] + 0.5 * dz]))
    for i, (cx, cy, hx, hy, yaw) in enumerate(box_array(world.boxes)):
        p = f"{path}/boxes/{i}"
        meshcat.SetObject(p, Box(2.0 * float(hx), 2.0 * float(hy), dz), _color(s.box_rgba))
        meshcat.SetTransform(p, RigidTransform(RotationMatrix.MakeZRotation(float(yaw)),
                                               [float(cx), float(cy), b[4] + 0.5 * dz]))
    alt = float(world.altitude)
    sx, sy = world.start
    gx, gy = world.goal
    meshcat.SetObject(path + "/start", Cylinder(s.start_marker_radius, s.marker_thickness),
                      _color(s.start_rgba))
    meshcat.SetTransform(path + "/start", RigidTransform([sx, sy, b[4] + 0.5 * s.marker_thickness]))
    meshcat.SetLine(path + "/start_pole", np.array([[sx, sy, b[4]], [sx, sy, alt]]).T, 1.0,
                    _color(s.start_rgba))
    meshcat.SetObject(path + "/goal_marker", Cylinder(s.start_marker_radius, s.marker_thickness),
                      _color(s.goal_rgba))
    meshcat.SetTransform(path + "/goal_marker",
                         RigidTransform([gx, gy, b[4] + 0.5 * s.marker_thickness]))
    meshcat.SetObject(path + "/goal", Sphere(s.goal_radius), _color(s.goal_rgba))
    meshcat.SetTransform(path + "/goal", RigidTransform([gx, gy, alt]))
    meshcat.SetLine(path + "/goal_pole", np.array([[gx, gy, b[4]], [gx, gy, alt]]).T, 1.0,
                    _color(s.goal_rgba))
    if camera:
        frame_world(meshcat, world, s)


def draw_tree(meshcat, edges_xyz_list, path_xyz=None, style: VisualStyle | None = None,
              altitude: float | None = None, path: str = PLAN_PATH) -> None:
    """The RRT tree (magenta line segments) and the chosen path (:func:`draw_path`).

    ``edges_xyz_list``: one array per edge, (N, 3) points, (N, 4) rows
    (t, x, y, z) as in ``Tree.edges``, or (N, 2) at ``altitude``; None
    entries (roots) are skipped.  ``path_xyz``: (M, 2|3) waypoints or None.
    Each call replaces the previous tree and path.
    """
    s = style if style is not None else VisualStyle()
    starts, ends = [], []
    for e in edges_xyz_list or []:
        if e is None or len(e) < 2:
            continue
        pts = _as_xyz(e, altitude)
        if len(pts) > s.tree_max_points_per_edge:
            idx = np.unique(np.linspace(0, len(pts) - 1, s.tree_max_points_per_edge).round()
                            .astype(int))
            pts = pts[idx]
        starts.append(pts[:-1])
        ends.append(pts[1:])
    if starts:
        meshcat.SetLineSegments(path + "/tree", np.vstack(starts).T, np.vstack(ends).T,
                                s.tree_line_width, _color(s.tree_rgba))
    else:
        meshcat.Delete(path + "/tree")
    draw_path(meshcat, path_xyz, style, altitude, path)


def draw_path(meshcat, path_xyz, style: VisualStyle | None = None,
              altitude: float | None = None, path: str = PLAN_PATH) -> None:
    """The chosen path through waypoints (M, 2|3) [m]: green tubes with a
    ball at each waypoint (a WebGL line is one pixel wide); None clears it."""
    s = style if style is not None else VisualStyle()
    meshcat.Delete(path + "/path")
    if path_xyz is None or len(path_xyz) < 2:
        return
    pts = _as_xyz(path_xyz, altitude)
    rgba = _color(s.path_rgba)
    for i, p in enumerate(pts):
        meshcat.SetObject(f"{path}/path/waypoint_{i}", Sphere(s.waypoint_radius), rgba)
        meshcat.SetTransform(f"{path}/path/waypoint_{i}", RigidTransform(p))
    for i, (a, b) in enumerate(zip(pts[:-1], pts[1:])):
        d = b - a
        L = float(np.linalg.norm(d))
        if L <= 0.0:
            continue
        name = f"{path}/path/segment_{i}"
        meshcat.SetObject(name, Cylinder(s.path_tube_radius, L), rgba)
        meshcat.SetTransform(name, RigidTransform(RotationMatrix.MakeFromOneVector(d, 2),
                                                  0.5 * (a + b)))


_delta_ball_radius = {}  # (id(meshcat), path) -> radius drawn [m]


def draw_delta_ball(meshcat, center, radius: float, time: float | None = None,
                    style: VisualStyle | None = None, path: str = DELTA_BALL_PATH) -> None:
    """The translucent delta-ball of ``radius`` [m] around ``center`` (3) [m].

    Call again to move it; with ``time`` [s] the move is also recorded (the
    radius cannot be animated: the sphere is re-made only when it changes).
    """
    s = style if style is not None else VisualStyle()
    key = (id(meshcat), path)
    if _delta_ball_radius.get(key) != radius or not meshcat.HasPath(path):
        meshcat.SetObject(path, Sphere(float(radius)), _color(s.delta_ball_rgba))
        _delta_ball_radius[key] = radius
    X = RigidTransform(np.asarray(center, dtype=float).reshape(3))
    if time is None:
        meshcat.SetTransform(path, X)
    else:
        meshcat.SetTransform(path, X, time + _RECORD_EPS)


# -- replay of a logged flight ----------------------------------------------------------


MOVERS_PATH = WORLD_PATH + "/movers"
SENSING_PATH = WORLD_PATH + "/sensing_range"
_MOVER_RGBA = (0.85, 0.35, 0.1, 0.85)  # orange: a moving obstacle
_SENSING_RGBA = (0.1, 0.6, 0.9, 0.8)  # blue ring: what the vehicle can sense


def draw_movers(meshcat, world, t: float = 0.0, vehicle_xy=None, time: float | None = None,
                setup: bool = False) -> None:
    """The world's moving obstacles (ceiling-high orange cylinders) where they
    are at mission time ``t`` [s], and the sensing range (a blue ring of
    ``world.sensing_range`` + each mover's radius is not drawn; the ring is
    the range around the vehicle's centre ``vehicle_xy`` at the flight
    altitude).  ``setup`` makes the objects; with ``time`` [s] the moves are
    recorded (the saved HTML replay animates them)."""
    movers = getattr(world, "movers", None) or []
    if not movers:
        return
    b = [float(v) for v in world.bounds]
    dz = b[5] - b[4]
    if setup:
        for i, m in enumerate(movers):
            shape = Cylinder(float(m.radius), dz) if m.size is None else \
                Box(float(m.size[0]), float(m.size[1]), dz)
            meshcat.SetObject(f"{MOVERS_PATH}/{i}", shape, _color(_MOVER_RGBA))
        a = np.linspace(0.0, 2 * np.pi, 73)
        r = float(world.sensing_range)
        ring = np.vstack([r * np.cos(a), r * np.sin(a), np.zeros_like(a)])
        meshcat.SetLine(SENSING_PATH, ring, 2.0, _color(_SENSING_RGBA))
    for i, m in enumerate(movers):
        p = m.position(float(t))
        X = RigidTransform(RotationMatrix.MakeZRotation(float(m.heading(float(t))[0])),
                           [float(p[0]), float(p[1]), b[4] + 0.5 * dz])
        if time is None:
            meshcat.SetTransform(f"{MOVERS_PATH}/{i}", X)
        else:
            meshcat.SetTransform(f"{MOVERS_PATH}/{i}", X, time + _RECORD_EPS)
    if vehicle_xy is not None:
        X = RigidTransform([float(vehicle_xy[0]), float(vehicle_xy[1]), float(world.altitude)])
        if time is None:
            meshcat.SetTransform(SENSING_PATH, X)
        else:
            meshcat.SetTransform(SENSING_PATH, X, time + _RECORD_EPS)
