"""A waypoint follower: the position set-point that walks a list of waypoints."""

import math

import numpy as np
from pydrake.systems.framework import EventStatus, LeafSystem

from ..geometry import box_array, box_distance


class WaypointFollower(LeafSystem):
    """Outputs the current waypoint as ``position_desired`` and moves to the
    next one when the vehicle is within ``radius`` of it with a filtered
    speed below ``speed_bound`` (``speed_bound = inf``: pass through).

    If ``hold_on_failure``, the first change of ``detected_health`` freezes
    the set-point at the position measured then (the mission's "hold while
    the controller switches and spins up"); later the caller may replan.
    With ``pillars`` ([x, y, r] rows), ``boxes`` (the world's box mappings,
    or rows of :func:`rotorloss_drake.geometry.box_array`) and/or
    ``walls`` ([x_min, x_max, y_min, y_max]) the hold point retreats: among
    points within ``retreat_radius`` of the vehicle (0.1 m grid) it takes
    the one whose distance to the nearest pillar or box surface or wall is
    largest, up to ``hold_clearance``
    (beyond which the nearest such point wins) - room for the excursion of
    the spin-up and for the drift of a later landing.

    ``yaw_desired`` is the four-rotor controller's heading [rad]: the
    constant ``yaw_desired`` or, with ``track_yaw_offset`` set, the heading
    of the current leg (from where the vehicle is when the leg begins to its
    waypoint) plus that offset, taking of the two equivalent headings (mod pi)
    the one nearer the previous set-point.  The mission sets the offset
    that turns the measured axis of the transition swing along the track
    (:mod:`rotorloss_drake.envelope`): a loss then swings the vehicle forward
    or back along its route, not sideways into what it passes.

    ``release`` ((N,) [s], optional): the follower leaves waypoint i for
    the next one no earlier than ``release[i]`` (a planned wait: the vehicle
    holds at the waypoint until then; -inf: no wait).

    Discrete state: [index, held (0/1), hold x, hold y, hold z, yaw, index
    of the heading's leg], updated every ``period`` seconds (the flight
    controller's rate; 0: every integrator step).

    .. pydrake_system::

        name: WaypointFollower
        input_ports:
        - position_velocity
        - detected_health
        output_ports:
        - position_desired
        - waypoint_index
        - yaw_desired
    """

    # A leg shorter than this keeps the previous heading [m].
    MIN_LEG = 0.2

    def __init__(self, waypoints, radius: float, speed_bound: float = np.inf,
                 hold_on_failure: bool = False, initial_health=(1.0, 1.0, 1.0, 1.0),
                 pillars=None, hold_clearance: float = 0.0, retreat_radius: float = 1.0,
                 yaw_desired: float = 0.0, track_yaw_offset=None, walls=None,
                 period: float = 0.0, boxes=None, release=None):
        super().__init__()
        self.track_yaw_offset = None if track_yaw_offset is None else float(track_yaw_offset)
        self._pillars = np.zeros((0, 3)) if pillars is None else \
            np.asarray(pillars, dtype=float).reshape(-1, 3)
        self._boxes = box_array(boxes if boxes is not None else [])
        self._walls = None if walls is None else np.asarray(walls, dtype=float)[0:4]
        self.hold_clearance = float(hold_clearance)
        g = np.round(np.arange(-retreat_radius, retreat_radius + 1e-9, 0.1), 9)
        gx, gy = np.meshgrid(g, g)
        keep = gx ** 2 + gy ** 2 <= retreat_radius ** 2 + 1e-9
        self._offsets = np.column_stack([gx[keep], gy[keep]])
        self.waypoints = np.asarray(waypoints, dtype=float).reshape(-1, 3)
        if len(self.waypoints) == 0:
            raise ValueError("a waypoint follower needs at least one waypoint")
        self.release = None
        if release is not None:
            self.release = np.asarray(release, dtype=float).reshape(-1)
            if len(self.release) != len(self.waypoints):
                raise ValueError(f"release: {len(self.release)} times for "
                                 f"{len(self.waypoints)} waypoints")
            if not np.any(np.isfinite(self.release)):
                self.release = None
        self.radius = float(radius)
        self.speed_bound = float(speed_bound)
        self.hold_on_failure = hold_on_failure
        self._h0 = np.asarray(initial_health, dtype=float)
        self._pv = self.DeclareVectorInputPort("position_velocity", 6)
        self._health = self.DeclareVectorInputPort("detected_health", 4)
        s0 = np.zeros(7)
        s0[5] = float(yaw_desired)
        s0[6] = -1.0  # index whose leg heading is set (-1: none yet)
        self._s = self.DeclareDiscreteState(s0)
        self.DeclareVectorOutputPort("position_desired", 3, self._calc,
                                     prerequisites_of_calc={self.xd_ticket()})
        self.DeclareVectorOutputPort("waypoint_index", 1, self._calc_index,
                                     prerequisites_of_calc={self.xd_ticket()})
        self.DeclareVectorOutputPort("yaw_desired", 1, self._calc_yaw,
                                     prerequisites_of_calc={self.xd_ticket()})
        if period > 0:
            self.DeclarePeriodicDiscreteUpdateEvent(period, 0.0, self._update)
        else:
            self.DeclarePerStepDiscreteUpdateEvent(self._update)

    def hold_point(self, p) -> np.ndarray:
        """Where to hold after a failure detected at position ``p`` [m]."""
        if (len(self._pillars) == 0 and len(self._boxes) == 0 and self._walls is None) \
                or self.hold_clearance <= 0:
            return np.array(p, dtype=float)
        c = p[0:2] + self._offsets
        clear = np.full(len(c), self.hold_clearance)
        if len(self._pillars):
            d = np.hypot(c[:, 0:1] - self._pillars[None, :, 0],
                         c[:, 1:2] - self._pillars[None, :, 1])
            clear = np.minimum(clear, np.min(d - self._pillars[None, :, 2], axis=1))
        if len(self._boxes):
            clear = np.minimum(clear, np.min(box_distance(c, self._boxes), axis=1))
        if self._walls is not None:
            w = self._walls
            clear = np.minimum.reduce([clear, c[:, 0] - w[0], w[1] - c[:, 0], c[:, 1] - w[2],
                                       w[3] - c[:, 1]])
        dist = np.hypot(self._offsets[:, 0], self._offsets[:, 1])
        best = np.lexsort((dist, -np.round(clear, 3)))[0]
        return np.array([c[best, 0], c[best, 1], p[2]])

    def _calc(self, context, output):
        s = context.get_discrete_state(self._s).get_value()
        if s[1] > 0.5:
            output.SetFromVector(s[2:5])
        else:
            output.SetFromVector(self.waypoints[int(s[0])])

    def _calc_index(self, context, output):
        output.SetFromVector([context.get_discrete_state(self._s).get_value()[0]])

    def _calc_yaw(self, context, output):
        output.SetFromVector([context.get_discrete_state(self._s).get_value()[5]])

    def set_heading(self, context, yaw: float) -> None:
        """Set the heading set-point [rad] of the current leg in ``context``."""
        s = context.get_discrete_state(self._s).get_value().copy()
        s[5], s[6] = float(yaw), s[0]
        context.SetDiscreteState(self._s, s)

    def held(self, context) -> bool:
        """Is the set-point frozen at a hold point (a failure was detected)?"""
        return bool(context.get_discrete_state(self._s).get_value()[1] > 0.5)

    def hold_position(self, context) -> np.ndarray:
        """The hold point [x, y, z] [m] (meaningful once :meth:`held`)."""
        return context.get_discrete_state(self._s).get_value()[2:5].copy()

    def set_hold_point(self, context, p) -> None:
        """Hold at ``p`` ([x, y, z] [m]) from now on in ``context`` (the
        mission moves the hold point away from a predicted moving obstacle)."""
        s = context.get_discrete_state(self._s).get_value().copy()
        s[1], s[2:5] = 1.0, np.asarray(p, dtype=float)
        context.SetDiscreteState(self._s, s)

    def set_previous_heading(self, context, yaw: float) -> None:
        """Start from the heading set-point ``yaw`` [rad] (a flight that goes
        on from another: its first leg turns from there, a short one keeps it)."""
        s = context.get_discrete_state(self._s).get_value().copy()
        s[5] = float(yaw)
        context.SetDiscreteState(self._s, s)

    def heading(self, context) -> float:
        """The heading set-point now [rad]."""
        return float(context.get_discrete_state(self._s).get_value()[5])

    def leg_yaw(self, p, i: int, previous: float) -> float:
        """The heading set-point for the leg from ``p`` to waypoint ``i`` [rad]."""
        d = self.waypoints[i, 0:2] - np.asarray(p[0:2], dtype=float)
        if self.track_yaw_offset is None or math.hypot(d[0], d[1]) < self.MIN_LEG:
            return previous
        psi = math.atan2(d[1], d[0]) + self.track_yaw_offset
        # psi and psi + pi are equivalent for the swing axis: the nearer one.
        k = round((previous - psi) / math.pi)
        return psi + k * math.pi

    def _update(self, context, discrete_state):
        s = context.get_discrete_state(self._s).get_value().copy()
        pv = self._pv.Eval(context)
        if s[1] < 0.5 and self.hold_on_failure and \
                not np.array_equal(self._health.Eval(context), self._h0):
            s[1] = 1.0
            s[2:5] = self.hold_point(pv[0:3])
        elif s[1] < 0.5:
            i = int(s[0])
            if i < len(self.waypoints) - 1:
                d = pv[0:3] - self.waypoints[i]
                if d.dot(d) < self.radius ** 2 and pv[3:6].dot(pv[3:6]) < self.speed_bound ** 2 \
                        and (self.release is None or context.get_time() >= self.release[i]):
                    s[0] = i + 1
            if int(s[6]) != int(s[0]):
                s[5] = self.leg_yaw(pv[0:3], int(s[0]), s[5])
                s[6] = s[0]
        discrete_state.get_mutable_vector(self._s).SetFromVector(s)
        return EventStatus.Succeeded()
