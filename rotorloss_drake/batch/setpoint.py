"""N position set-points in one Drake system, each frozen where its vehicle's loss is detected."""

import numpy as np
from pydrake.systems.framework import EventStatus, LeafSystem


class BatchedHoldSetpoint(LeafSystem):
    """N set-points ``goals`` (3 N) [m] that, with ``hold_on_failure``, each
    freeze at the filtered position its vehicle has at the first update
    after its ``detected_health`` changes from all healthy - what
    :class:`~rotorloss_drake.control.waypoints.WaypointFollower` does on a
    leg it does not leave, without pillars or walls to retreat from (the
    swing flights of :mod:`rotorloss_drake.envelope`).  Without it, fixed
    set-points.

    .. pydrake_system::

        name: BatchedHoldSetpoint
        input_ports:
        - position_velocity
        - detected_health
        output_ports:
        - position_desired

    ``position_velocity`` (6 N), ``detected_health`` (4 N), ``position_desired``
    (3 N) [m], component-major.  Discrete state: per vehicle held (0/1) and
    the hold point, updated every ``period`` s.
    """

    def __init__(self, n: int, period: float, hold_on_failure: bool = True):
        super().__init__()
        self.n = n = int(n)
        self.hold_on_failure = bool(hold_on_failure)
        self._pv = self.DeclareVectorInputPort("position_velocity", 6 * n)
        self._health = self.DeclareVectorInputPort("detected_health", 4 * n)
        self._goal = self.DeclareDiscreteState(np.zeros(3 * n))
        self._held = self.DeclareDiscreteState(np.zeros(n))
        self._hold = self.DeclareDiscreteState(np.zeros(3 * n))
        self.DeclareVectorOutputPort("position_desired", 3 * n, self._calc,
                                     prerequisites_of_calc={self.xd_ticket()})
        if self.hold_on_failure:
            self.DeclarePeriodicDiscreteUpdateEvent(float(period), 0.0, self._update)

    def set_goals(self, context, goals) -> None:
        """The set-points (3, N) [m], none held."""
        context.SetDiscreteState(self._goal, np.asarray(goals, float).reshape(3, self.n).ravel())
        context.SetDiscreteState(self._held, np.zeros(self.n))

    def held(self, context) -> np.ndarray:
        """(N,) True where the set-point is frozen at a hold point."""
        return context.get_discrete_state(self._held).get_value() > 0.5

    def _calc(self, context, output):
        held = self.held(context)
        goal = context.get_discrete_state(self._goal).get_value().reshape(3, self.n)
        if held.any():
            hold = context.get_discrete_state(self._hold).get_value().reshape(3, self.n)
            goal = np.where(held[None, :], hold, goal)
        output.SetFromVector(goal.ravel())

    def _update(self, context, discrete_state):
        held = self.held(context)
        if held.all():
            return EventStatus.DidNothing()
        h = self._health.Eval(context).reshape(4, self.n)
        new = ~held & np.any(h != 1.0, axis=0)
        if not new.any():
            return EventStatus.DidNothing()
        pv = self._pv.Eval(context).reshape(6, self.n)
        hold = context.get_discrete_state(self._hold).get_value().reshape(3, self.n).copy()
        hold[:, new] = pv[0:3, new]
        discrete_state.set_value(self._hold, hold.ravel())
        discrete_state.set_value(self._held, (held | new).astype(float))
        return EventStatus.Succeeded()
