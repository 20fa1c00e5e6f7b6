"""Failure detection after a delay."""

import numpy as np
from pydrake.systems.framework import EventStatus, LeafSystem


class FailureDetector(LeafSystem):
    """Reports the true rotor health ``delay`` seconds after it changes.

    Discrete state: the detected health (4), the time a change was first
    seen (NaN if none pending) and the time of the last switch.  An update
    every ``period`` seconds (the flight controller's rate; 0: every
    integrator step) compares the true health with the detected one, so
    detection lands on the first update at or after ``t_change + delay``.

    .. pydrake_system::

        name: FailureDetector
        input_ports:
        - rotor_health
        output_ports:
        - detected_health
        - switch_time
    """

    NEVER = -1.0e9  # [s] switch time meaning "long ago": schedules are complete

    def __init__(self, delay: float, period: float = 0.0):
        super().__init__()
        if delay < 0:
            raise ValueError(f"detection delay {delay!r} s is negative: must be >= 0")
        self.delay = float(delay)
        self._in = self.DeclareVectorInputPort("rotor_health", 4)
        self._h = self.DeclareDiscreteState(np.ones(4))
        self._pending = self.DeclareDiscreteState(np.array([np.nan]))
        self._sw = self.DeclareDiscreteState(np.array([self.NEVER]))
        self.DeclareStateOutputPort("detected_health", self._h)
        self.DeclareStateOutputPort("switch_time", self._sw)
        if period > 0:
            self.DeclarePeriodicDiscreteUpdateEvent(period, 0.0, self._update)
        else:
            self.DeclarePerStepDiscreteUpdateEvent(self._update)

    def set_detected(self, context, health, switch_time=NEVER):
        """Start with ``health`` already detected (e.g. a planner's FLY)."""
        context.SetDiscreteState(self._h, np.asarray(health, dtype=float))
        context.SetDiscreteState(self._pending, np.array([np.nan]))
        context.SetDiscreteState(self._sw, np.array([float(switch_time)]))

    def _update(self, context, discrete_state):
        # Lists, not numpy: this runs at every controller sample.
        true = self._in.Eval(context).tolist()
        det = context.get_discrete_state(self._h).get_value().tolist()
        pending = context.get_discrete_state(self._pending).get_value()[0]
        if true == det:
            if pending == pending:  # a change that reverted: nothing pending
                discrete_state.get_mutable_vector(self._pending).SetFromVector([np.nan])
                return EventStatus.Succeeded()
            return EventStatus.DidNothing()  # the state carries over
        t = context.get_time()
        if pending != pending:  # NaN: a new change
            discrete_state.get_mutable_vector(self._pending).SetFromVector(np.array([t]))
            pending = t
        if t >= pending + self.delay - 1e-12:
            discrete_state.get_mutable_vector(self._h).SetFromVector(np.array(true))
            discrete_state.get_mutable_vector(self._pending).SetFromVector([np.nan])
            discrete_state.get_mutable_vector(self._sw).SetFromVector(np.array([t]))
        return EventStatus.Succeeded()
