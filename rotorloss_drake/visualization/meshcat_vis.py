"""The vehicle, its trail, the world and the plan in Drake's Meshcat.

Everything is built from Meshcat primitives in code (no downloaded model):

- the vehicle (path ``/rotorloss/vehicle``, the body frame B): an orange
  flattened-cylinder body with a white nose on +x_B (towards rotor 1), four
  dark arms, and per rotor a translucent disc coloured by its spin direction
  (blue: +1, counter-clockwise seen from above; yellow: -1, clockwise), a
  static arrow arc showing that direction, and a blade bar that turns about
  z_B in that direction at a slowed-down visual rate (proportional to the
  actual rotor speed, :attr:`VisualStyle.spin_rate_at_hover` at hover).  A
  lost rotor (health 0) shows a red disc and its blade bar stops;
- the trail of the flown path (``/rotorloss/trail``), in chunks of
  :attr:`VisualStyle.trail_chunk_points` points: each publish re-sends only
  the current chunk, and the length is capped;
- the world (``/rotorloss/world``): the ground, the workspace box, the
  pillars, start and goal;
- the plan (``/rotorloss/plan``): the RRT tree, the chosen path and the
  delta-ball around the next waypoint.

Recording: Meshcat animations hold transforms and properties only, so state
changes (lost rotor, trail growth) are shown by switching ``visible`` of
objects made up front.  Every transform and property is set with
``time_in_recording``; between ``meshcat.StartRecording()`` and
:func:`write_replay` they go into the animation of the saved HTML (its time
slider).  Outside a recording that time is ignored.

Two ways to animate: :class:`QuadrotorVisualizer`, a Drake system in the
simulated diagram (live, ``--meshcat``), and :func:`replay_flight`, which
plays a logged flight (times, states) for flights computed without a
visualiser in the loop (planning, missions).  Both draw with one
:class:`VehicleDrawer`.
"""

from __future__ import annotations

import dataclasses as dc
import math
import os
import time as _time
from typing import Callable, List, Optional

import numpy as np
from pydrake.common.eigen_geometry import Quaternion
from pydrake.geometry import Box, Cylinder, Rgba, Sphere
from pydrake.math import RigidTransform, RotationMatrix
from pydrake.systems.framework import EventStatus, LeafSystem

from .. import dynamics
from ..params import VehicleParams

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


def _pose_WB(x) -> RigidTransform:
    q = np.asarray(x[dynamics.QUAT], dtype=float)
    n = math.sqrt(float(q.dot(q)))
    q = q / n if n > 0 else np.array([1.0, 0.0, 0.0, 0.0])
    return RigidTransform(Quaternion(q), np.asarray(x[dynamics.POS], dtype=float))


class VehicleDrawer:
    """Draws the vehicle and its trail into a Meshcat; no Drake system.

    ``draw(t, x, health)`` sets every transform and visibility for one frame
    at time ``t`` [s] from the plant state ``x`` (17) and the rotor health (4).
    """

    def __init__(self, meshcat, vehicle: VehicleParams | None = None,
                 style: VisualStyle | None = None, path: str = VEHICLE_PATH,
                 trail_path: str = TRAIL_PATH):
        self.meshcat = meshcat
        self.vehicle = vehicle if vehicle is not None else VehicleParams()
        self.style = style if style is not None else VisualStyle()
        self.path = path
        self.trail_path = trail_path
        self._hover = self.vehicle.hover_rotor_speed()  # [rad/s]
        self._theta = np.zeros(4)  # blade angles about z_B [rad]
        self._last_t = None
        self._chunks: List[list] = []  # [path, points, drawn]
        self._n_chunks = 0
        self._n_trail = 0
        self._t_first = None

    def rotor_path(self, i: int) -> str:
        """Meshcat path of rotor ``i`` (0-based; named rotor_1 .. rotor_4)."""
        return f"{self.path}/rotor_{i + 1}"

    @property
    def trail_points(self) -> int:
        """Points the trail holds (each chunk repeats its predecessor's last)."""
        return self._n_trail

    @property
    def blade_angles(self) -> np.ndarray:
        """The current visual blade angles about z_B [rad]."""
        return self._theta.copy()

    def setup(self) -> None:
        """(Re)create every object; clear the trail."""
        m, s, vp = self.meshcat, self.style, self.vehicle
        k = s.vehicle_scale
        m.Delete(self.path)
        m.SetObject(self.path + "/body", Cylinder(k * s.body_radius, k * s.body_height),
                    _color(s.body_rgba))
        m.SetObject(self.path + "/nose", Sphere(k * s.nose_radius), _color(s.nose_rgba))
        m.SetTransform(self.path + "/nose", RigidTransform([k * s.body_radius, 0.0, 0.0]))
        prop_r = k * (s.propeller_radius if s.propeller_radius is not None
                      else max(vp.radius - vp.arm_length, 0.3 * vp.arm_length))
        z_rotor = k * (0.5 * s.arm_height + s.motor_height)
        for i, (x, y) in enumerate(vp.rotor_positions()):
            x, y = k * x, k * y
            arm = f"{self.path}/arm_{i + 1}"
            m.SetObject(arm, Box(math.hypot(x, y), k * s.arm_width, k * s.arm_height),
                        _color(s.arm_rgba))
            m.SetTransform(arm, RigidTransform(RotationMatrix.MakeZRotation(math.atan2(y, x)),
                                               [0.5 * x, 0.5 * y, 0.0]))
            rp = self.rotor_path(i)
            m.SetTransform(rp, RigidTransform([x, y, z_rotor]))
            m.SetObject(rp + "/motor", Cylinder(k * s.motor_radius, k * s.motor_height),
                        _color(s.motor_rgba))
            m.SetTransform(rp + "/motor", RigidTransform([0.0, 0.0, -0.5 * k * s.motor_height]))
            spin = vp.rotor_spin[i]
            disc_rgba = s.disc_ccw_rgba if spin > 0 else s.disc_cw_rgba
            m.SetObject(rp + "/disc", Cylinder(prop_r, k * s.disc_thickness), _color(disc_rgba))
            m.SetObject(rp + "/disc_lost", Cylinder(prop_r, k * s.disc_thickness),
                        _color(s.lost_rgba))
            m.SetProperty(rp + "/disc_lost", "visible", False)
            m.SetObject(rp + "/blades/bar",
                        Box(2.0 * 0.95 * prop_r, k * s.blade_width, k * s.blade_thickness),
                        _color(s.blade_rgba))
            m.SetTransform(rp + "/blades",
                           RigidTransform([0.0, 0.0, k * (s.disc_thickness + s.blade_thickness)]))
            m.SetLine(rp + "/spin_arrow", self._spin_arrow(spin, s.arrow_radius_fraction * prop_r,
                                                           k * (s.disc_thickness + 0.002)),
                      2.0, _darker(disc_rgba))
        self.reset()

    def _spin_arrow(self, spin, r, z) -> np.ndarray:
        """A 3 x N polyline: an arc of ``arrow_arc`` in the spin direction
        with an arrowhead at its end (rotor frame)."""
        a0 = -0.5 * math.pi
        a = a0 + spin * np.linspace(0.0, self.style.arrow_arc, 40)
        pts = [np.array([r * math.cos(v), r * math.sin(v), z]) for v in a]
        ae = a[-1]
        end = pts[-1]
        tangent = spin * np.array([-math.sin(ae), math.cos(ae), 0.0])
        radial = np.array([math.cos(ae), math.sin(ae), 0.0])
        h = 0.35 * r
        pts += [end - h * tangent + 0.6 * h * radial, end, end - h * tangent - 0.6 * h * radial]
        return np.array(pts).T

    def reset(self) -> None:
        """Forget the trail and blade angles (a new flight)."""
        self.meshcat.Delete(self.trail_path)
        self._theta = np.zeros(4)
        self._last_t = None
        self._chunks = []
        self._n_chunks = 0
        self._n_trail = 0
        self._t_first = None

    def draw(self, t: float, x, health=None) -> None:
        """One frame at time ``t`` [s]: state ``x`` (17), ``health`` (4, None = healthy)."""
        m, s = self.meshcat, self.style
        x = np.asarray(x, dtype=float)
        health = np.ones(4) if health is None else np.asarray(health, dtype=float)
        if self._last_t is not None and t < self._last_t:
            self.reset()  # time went back: a new flight
        # A second draw at the same time (initialisation and periodic publish
        # at t0) adds no trail point.
        repeat = self._last_t is not None and t == self._last_t
        dt = 0.0 if self._last_t is None else min(t - self._last_t, s.max_spin_step)
        self._last_t = t
        tr = t + _RECORD_EPS
        m.SetTransform(self.path, _pose_WB(x), tr)
        z_blades = s.vehicle_scale * (s.disc_thickness + s.blade_thickness)
        for i in range(4):
            lost = bool(health[i] <= 0.0)
            if not lost:
                rate = min(s.spin_rate_at_hover * abs(x[dynamics.ROTORS][i]) / self._hover,
                           s.spin_rate_max)
                self._theta[i] = (self._theta[i] + self.vehicle.rotor_spin[i] * rate * dt) \
                    % (2.0 * math.pi)
            rp = self.rotor_path(i)
            m.SetTransform(rp + "/blades", RigidTransform(
                RotationMatrix.MakeZRotation(self._theta[i]), [0.0, 0.0, z_blades]), tr)
            m.SetProperty(rp + "/disc", "visible", not lost, tr)
            m.SetProperty(rp + "/disc_lost", "visible", lost, tr)
        if not repeat:
            self._append_trail(t, x[dynamics.POS])

    def _append_trail(self, t, p) -> None:
        m, s = self.meshcat, self.style
        if self._t_first is None:
            self._t_first = t
        if not self._chunks or len(self._chunks[-1][1]) >= s.trail_chunk_points:
            start = [self._chunks[-1][1][-1]] if self._chunks else []
            self._chunks.append([f"{self.trail_path}/{self._n_chunks}", start, False])
            self._n_chunks += 1
            self._n_trail += len(start)
        chunk = self._chunks[-1]
        chunk[1].append(np.array(p, dtype=float))
        self._n_trail += 1
        if len(chunk[1]) >= 2:
            m.SetLine(chunk[0], np.array(chunk[1]).T, s.trail_line_width, _color(s.trail_rgba))
            if not chunk[2]:
                # Hidden in the replay until the time it was drawn.
                m.SetProperty(chunk[0], "visible", False, self._t_first + _RECORD_EPS)
                m.SetProperty(chunk[0], "visible", True, t + _RECORD_EPS)
                chunk[2] = True
        while self._n_trail > s.trail_max_points and len(self._chunks) > 1:
            path, pts, _ = self._chunks.pop(0)
            m.Delete(path)
            self._n_trail -= len(pts)


class QuadrotorVisualizer(LeafSystem):
    """Publishes the vehicle's pose, rotor spin, lost rotors and trail to Meshcat.

    .. pydrake_system::

        name: QuadrotorVisualizer
        input_ports:
        - state
        - rotor_health

    - ``state`` (17): the plant state (p_W [m], v_W, q_WB wxyz, w_B, rotor
      speeds [rad/s]).
    - ``rotor_health`` (4) in [0, 1]: 0 = lost (red disc, blades stop).
      Unconnected = healthy.

    Publishes every ``publish_period`` [s] (default 1/30 s), at
    initialisation (which recreates the objects and clears the trail) and on
    a forced publish.  Every transform carries its time, so a Meshcat
    recording (``meshcat.StartRecording()`` ... :func:`write_replay`) holds
    the flight.
    """

    def __init__(self, meshcat, vehicle: VehicleParams | None = None,
                 publish_period: float = 1.0 / 30.0, style: VisualStyle | None = None,
                 path: str = VEHICLE_PATH, trail_path: str = TRAIL_PATH):
        super().__init__()
        if not (publish_period > 0 and math.isfinite(publish_period)):
            raise ValueError(f"publish_period {publish_period!r} s: must be a finite number > 0")
        self._meshcat = meshcat
        self.publish_period = publish_period  # [s]
        self.drawer = VehicleDrawer(meshcat, vehicle, style, path, trail_path)
        self._state_port = self.DeclareVectorInputPort("state", dynamics.STATE_SIZE)
        self._health_port = self.DeclareVectorInputPort("rotor_health", 4)
        self.DeclarePeriodicPublishEvent(publish_period, 0.0, self._on_publish)
        self.DeclareForcedPublishEvent(self._on_publish)
        self.DeclareInitializationPublishEvent(self._on_initialize)

    def get_state_input_port(self):
        return self._state_port

    def get_rotor_health_input_port(self):
        return self._health_port

    def _on_initialize(self, context):
        self.drawer.setup()
        return self._on_publish(context)

    def _on_publish(self, context):
        t = context.get_time()
        x = self._state_port.Eval(context)
        h = self._health_port.Eval(context) if self._health_port.HasValue(context) else None
        self.drawer.draw(t, x, h)
        self._meshcat.SetSimulationTime(t)
        return EventStatus.Succeeded()


def add_visualizer(builder, plant, health_source_port, meshcat,
                   vehicle: VehicleParams | None = None, publish_period: float = 1.0 / 30.0,
                   style: VisualStyle | None = None) -> QuadrotorVisualizer:
    """Add a :class:`QuadrotorVisualizer` named ``visualizer`` to ``builder``,
    fed by ``plant``'s ``state`` output and ``health_source_port`` (an output
    port with 4 healths, e.g. a FailureSchedule's ``rotor_health``; None =
    healthy)."""
    vehicle = vehicle if vehicle is not None else getattr(plant, "vehicle", None)
    vis = builder.AddNamedSystem(
        "visualizer", QuadrotorVisualizer(meshcat, vehicle, publish_period, style))
    builder.Connect(plant.GetOutputPort("state"), vis.get_state_input_port())
    if health_source_port is not None:
        builder.Connect(health_source_port, vis.get_rotor_health_input_port())
    return vis


def write_replay(meshcat, path, autoplay: bool = True) -> str:
    """Stop and publish the recording, write Meshcat's self-contained static
    HTML (scene, animation, time slider; opens offline) to ``path``.

    With ``autoplay`` the replay starts playing when opened; without, it
    shows the scene as last drawn (the end of the flight) until played.
    """
    meshcat.StopRecording()
    meshcat.get_mutable_recording().set_autoplay(autoplay)
    meshcat.PublishRecording()
    html = meshcat.StaticHtml()
    path = os.fspath(path)
    d = os.path.dirname(path)
    if d:
        os.makedirs(d, exist_ok=True)
    with open(path, "w", encoding="utf-8") as f:
        f.write(html)
    return path


def wait_for_connection(meshcat, timeout: float = 10.0, poll: float = 0.1) -> bool:
    """Wait up to ``timeout`` [s] for a browser to connect; True if one did."""
    end = _time.monotonic() + timeout
    while meshcat.GetNumActiveConnections() == 0:
        if _time.monotonic() >= end:
            return False
        _time.sleep(poll)
    return True


# -- camera -----------------------------------------------------------------------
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
    of the workspace height, start (blue ground disc) and goal (green sphere
    at the flight altitude over a green ground disc).  Hides Meshcat's own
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
def _health_function(spec, t_log) -> Callable[[float], np.ndarray]:
    """None (healthy), a callable t -> (4,), an array (4,) or (4, N) on
    ``t_log``, or a list of RotorFailure."""
    if spec is None:
        return lambda _t: np.ones(4)
    if callable(spec):
        return lambda t: np.asarray(spec(t), dtype=float)
    if isinstance(spec, (list, tuple)) and (not spec or hasattr(spec[0], "rotors")):
        from ..failure import FailureSchedule
        sched = FailureSchedule([dc.replace(f) for f in spec])
        return sched.health_at
    a = np.asarray(spec, dtype=float)
    if a.shape == (4,):
        return lambda _t: a
    if a.ndim == 2 and a.shape[0] == 4 and a.shape[1] == len(t_log):
        def at(t):
            i = int(np.clip(np.searchsorted(t_log, t, side="right") - 1, 0, len(t_log) - 1))
            return a[:, i]
        return at
    raise ValueError(f"health of shape {a.shape}: need (4,), (4, N) with N = len(t) = "
                     f"{len(t_log)}, a function of t or a list of RotorFailure")


def _resample(t, x, tf) -> np.ndarray:
    """States (17, len(tf)) at times ``tf``: linear, quaternion sign-aligned
    and normalised."""
    n = len(t)
    if n == 1:
        return np.repeat(x[:, :1], len(tf), axis=1)
    i = np.clip(np.searchsorted(t, tf, side="right") - 1, 0, n - 2)
    dt = t[i + 1] - t[i]
    a = np.where(dt > 0, (tf - t[i]) / np.where(dt > 0, dt, 1.0), 0.0).clip(0.0, 1.0)
    x0, x1 = x[:, i], x[:, i + 1].copy()
    q0, q1 = x0[dynamics.QUAT], x1[dynamics.QUAT]
    flip = np.sum(q0 * q1, axis=0) < 0
    q1[:, flip] *= -1.0
    x1[dynamics.QUAT] = q1
    out = x0 + a * (x1 - x0)
    q = out[dynamics.QUAT]
    out[dynamics.QUAT] = q / np.linalg.norm(q, axis=0)
    return out


def replay_flight(meshcat, t, x, health=None, vehicle: VehicleParams | None = None,
                  world=None, path=None, rate: float = 1.0, realtime: bool = False,
                  fps: float = 30.0, delta: float | None = None,
                  style: VisualStyle | None = None, camera: bool = True) -> np.ndarray:
    """Animate a logged flight and record it (the saved HTML's time slider).

    Args:
      t: sample times (N,) [s]; x: plant states (17, N), or positions only
        (3, N) [m] (e.g. a planner's flight rows t, x, y, z transposed): the
        vehicle is then drawn level with its rotors at hover speed.
      health: rotor health: None (healthy), a function t -> (4,), an array
        (4,) or (4, N), or a list of RotorFailure (e.g. ``FlightResult.failures``;
        add ``RotorFailure(initial_failed, 0.0)`` for rotors lost from the start).
      world: a World to draw (ground, pillars, start, goal) first.
      path: the chosen path, waypoints (M, 2) at the world's altitude or (M, 3).
      delta: with ``path``, the delta-ball [m] follows the next waypoint (the
        first not yet entered, in order).
      realtime: also play it live, at ``rate`` times real time.
      fps: frames per second of the animation [1/s].
      camera: frame the world, or else the flight.
    Returns:
      the frame times [s].  The frames join any earlier recording on this
      Meshcat (``meshcat.DeleteRecording()`` first for a fresh one); save with
      :func:`write_replay`.
    """
    t = np.asarray(t, dtype=float).ravel()
    x = np.asarray(x, dtype=float)
    if x.ndim != 2 or x.shape[0] not in (3, dynamics.STATE_SIZE) or x.shape[1] != len(t) \
            or not len(t):
        raise ValueError(f"states of shape {x.shape} for {len(t)} times: need "
                         f"({dynamics.STATE_SIZE}, N) or (3, N) with N = len(t) > 0")
    if x.shape[0] == 3:
        hover = np.array(dynamics.hover_state(vehicle if vehicle is not None
                                              else VehicleParams()))
        full = np.repeat(hover[:, None], len(t), axis=1)
        full[dynamics.POS] = x
        x = full
    if not (rate > 0 and math.isfinite(rate)):
        raise ValueError(f"rate {rate!r}: must be a finite number > 0")
    if not (fps > 0 and math.isfinite(fps)):
        raise ValueError(f"fps {fps!r}: must be a finite number > 0")
    health_at = _health_function(health, t)
    altitude = getattr(world, "altitude", None)
    waypoints = _as_xyz(path, altitude) if path is not None and len(path) else None
    if world is not None:
        draw_world(meshcat, world, style, camera=False)
    if waypoints is not None:
        draw_path(meshcat, waypoints, style)
    if camera:
        if world is not None:
            frame_world(meshcat, world, style)
        else:
            frame_points(meshcat, x[dynamics.POS].T)
    drawer = VehicleDrawer(meshcat, vehicle, style)
    drawer.setup()
    tf = np.arange(t[0], t[-1] + 0.5 / fps, 1.0 / fps)
    tf = tf[tf <= t[-1] + 1e-12]
    if tf[-1] < t[-1] - 1e-9:
        tf = np.append(tf, t[-1])
    xf = _resample(t, x, tf)
    meshcat.StartRecording(fps, True)
    wall0, k = _time.monotonic(), 0
    for j, tj in enumerate(tf):
        xj = xf[:, j]
        drawer.draw(float(tj), xj, health_at(float(tj)))
        if waypoints is not None and delta is not None:
            while k < len(waypoints) - 1 and \
                    np.linalg.norm(xj[dynamics.POS] - waypoints[k]) < delta:
                k += 1
            draw_delta_ball(meshcat, waypoints[k], delta, float(tj), style)
        if realtime:
            meshcat.SetSimulationTime(float(tj))
            wait = wall0 + (tj - tf[0]) / rate - _time.monotonic()
            if wait > 0:
                _time.sleep(wait)
    meshcat.StopRecording()
    meshcat.PublishRecording()
    return tf
