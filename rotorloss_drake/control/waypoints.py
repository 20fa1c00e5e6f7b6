"""A waypoint follower: the position set-point that walks a list of waypoints."""

import numpy as np
from pydrake.systems.framework import EventStatus, LeafSystem


class WaypointFollower(LeafSystem):
    """Outputs the current waypoint as ``position_desired`` and moves to the
    next one when the vehicle is within ``radius`` of it with a filtered
    speed below ``speed_bound`` (``speed_bound = inf``: pass through).

    If ``hold_on_failure``, the first change of ``detected_health`` freezes
    the set-point at the position measured then (the mission's "hold while
    the controller switches and spins up"); later the caller may replan.
    With ``pillars`` ([x, y, r] rows) the hold point retreats: among points
    within ``retreat_radius`` of the vehicle (0.1 m grid) it takes the one
    whose distance to the nearest pillar surface is largest, up to
    ``hold_clearance`` (beyond which the nearest such point wins) - room for
    the sideways excursion of the spin-up.

    Discrete state: [index, held (0/1), hold x, hold y, hold z].

    .. pydrake_system::

        name: WaypointFollower
        input_ports:
        - position_velocity
        - detected_health
        output_ports:
        - position_desired
        - waypoint_index
    """

    def __init__(self, waypoints, radius: float, speed_bound: float = np.inf,
                 hold_on_failure: bool = False, initial_health=(1.0, 1.0, 1.0, 1.0),
                 pillars=None, hold_clearance: float = 0.0, retreat_radius: float = 1.0):
        super().__init__()
        self._pillars = np.zeros((0, 3)) if pillars is None else \
            np.asarray(pillars, dtype=float).reshape(-1, 3)
        self.hold_clearance = float(hold_clearance)
        g = np.round(np.arange(-retreat_radius, retreat_radius + 1e-9, 0.1), 9)
        gx, gy = np.meshgrid(g, g)
        keep = gx ** 2 + gy ** 2 <= retreat_radius ** 2 + 1e-9
        self._offsets = np.column_stack([gx[keep], gy[keep]])
        self.waypoints = np.asarray(waypoints, dtype=float).reshape(-1, 3)
        if len(self.waypoints) == 0:
            raise ValueError("a waypoint follower needs at least one waypoint")
        self.radius = float(radius)
        self.speed_bound = float(speed_bound)
        self.hold_on_failure = hold_on_failure
        self._h0 = np.asarray(initial_health, dtype=float)
        self._pv = self.DeclareVectorInputPort("position_velocity", 6)
        self._health = self.DeclareVectorInputPort("detected_health", 4)
        self._s = self.DeclareDiscreteState(np.zeros(5))
        self.DeclareVectorOutputPort("position_desired", 3, self._calc,
                                     prerequisites_of_calc={self.xd_ticket()})
        self.DeclareVectorOutputPort("waypoint_index", 1, self._calc_index,
                                     prerequisites_of_calc={self.xd_ticket()})
        self.DeclarePerStepDiscreteUpdateEvent(self._update)

    def hold_point(self, p) -> np.ndarray:
        """Where to hold after a failure detected at position ``p`` [m]."""
        if len(self._pillars) == 0 or self.hold_clearance <= 0:
            return np.array(p, dtype=float)
        c = p[0:2] + self._offsets
        d = np.hypot(c[:, 0:1] - self._pillars[None, :, 0], c[:, 1:2] - self._pillars[None, :, 1])
        clear = np.minimum(np.min(d - self._pillars[None, :, 2], axis=1), self.hold_clearance)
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
                if d.dot(d) < self.radius ** 2 and pv[3:6].dot(pv[3:6]) < self.speed_bound ** 2:
                    s[0] = i + 1
        discrete_state.get_mutable_vector(self._s).SetFromVector(s)
        return EventStatus.Succeeded()
