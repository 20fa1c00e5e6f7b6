"""The vehicle and its trail in Meshcat: the drawer and the live visualiser system.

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

import math
from typing import List

import numpy as np
from pydrake.common.eigen_geometry import Quaternion
from pydrake.geometry import Box, Cylinder, Sphere
from pydrake.math import RigidTransform, RotationMatrix
from pydrake.systems.framework import EventStatus, LeafSystem

from .. import dynamics
from ..params import VehicleParams
from .style import _RECORD_EPS, TRAIL_PATH, VEHICLE_PATH, VisualStyle, _color, _darker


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
            rotor = self.rotor_path(i)
            m.SetTransform(rotor, RigidTransform([x, y, z_rotor]))
            m.SetObject(rotor + "/motor", Cylinder(k * s.motor_radius, k * s.motor_height),
                        _color(s.motor_rgba))
            m.SetTransform(rotor + "/motor", RigidTransform([0.0, 0.0, -0.5 * k * s.motor_height]))
            spin = vp.rotor_spin[i]
            disc_rgba = s.disc_ccw_rgba if spin > 0 else s.disc_cw_rgba
            m.SetObject(rotor + "/disc", Cylinder(prop_r, k * s.disc_thickness), _color(disc_rgba))
            m.SetObject(rotor + "/disc_lost", Cylinder(prop_r, k * s.disc_thickness),
                        _color(s.lost_rgba))
            m.SetProperty(rotor + "/disc_lost", "visible", False)
            m.SetObject(rotor + "/blades/bar",
                        Box(2.0 * 0.95 * prop_r, k * s.blade_width, k * s.blade_thickness),
                        _color(s.blade_rgba))
            m.SetTransform(rotor + "/blades",
                           RigidTransform([0.0, 0.0, k * (s.disc_thickness + s.blade_thickness)]))
            m.SetLine(rotor + "/spin_arrow",
                      self._spin_arrow(spin, s.arrow_radius_fraction * prop_r,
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
            rotor = self.rotor_path(i)
            m.SetTransform(rotor + "/blades", RigidTransform(
                RotationMatrix.MakeZRotation(self._theta[i]), [0.0, 0.0, z_blades]), tr)
            m.SetProperty(rotor + "/disc", "visible", not lost, tr)
            m.SetProperty(rotor + "/disc_lost", "visible", lost, tr)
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
