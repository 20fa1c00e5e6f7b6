"""Failure detection after a delay."""

import numpy as np
from pydrake.systems.framework import EventStatus, LeafSystem

from ..failure_cases import lost_rotors


class FailureDetector(LeafSystem):
    """The oracle: reports the true rotor health ``delay`` seconds after it
    changes (the paper's assumption).  A health below ``hstar`` (h*, see
    :func:`rotorloss_drake.control.fdi.h_star`) is reported as 0: that
    rotor is lost to the controllers, which stop it.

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
        - estimated_health
        - decision_record

    ``estimated_health`` is the true health as it was reported;
    ``decision_record`` (6): the first decision time [s] (NaN: none), the
    number of decisions, and per rotor 1 if it was ever reported below 1
    (as :class:`~rotorloss_drake.control.fdi.ResidualDetector`).
    """

    NEVER = -1.0e9  # [s] switch time meaning "long ago": schedules are complete

    def __init__(self, delay: float, period: float = 0.0, hstar: float = 0.0):
        super().__init__()
        if delay < 0:
            raise ValueError(f"detection delay {delay!r} s is negative: must be >= 0")
        self.delay = float(delay)
        self.hstar = float(hstar)
        self._in = self.DeclareVectorInputPort("rotor_health", 4)
        self._h = self.DeclareDiscreteState(np.ones(4))
        self._pending = self.DeclareDiscreteState(np.array([np.nan]))
        self._sw = self.DeclareDiscreteState(np.array([self.NEVER]))
        self._est = self.DeclareDiscreteState(np.ones(4))
        self._rec = self.DeclareDiscreteState(np.array([np.nan, 0.0, 0, 0, 0, 0]))
        self.DeclareStateOutputPort("detected_health", self._h)
        self.DeclareStateOutputPort("switch_time", self._sw)
        self.DeclareStateOutputPort("estimated_health", self._est)
        self.DeclareStateOutputPort("decision_record", self._rec)
        if period > 0:
            self.DeclarePeriodicDiscreteUpdateEvent(period, 0.0, self._update)
        else:
            self.DeclarePerStepDiscreteUpdateEvent(self._update)

    def set_detected(self, context, health, switch_time=NEVER):
        """Start with ``health`` already detected (e.g. a planner's FLY)."""
        context.SetDiscreteState(self._h, self._decided(np.asarray(health, dtype=float)))
        context.SetDiscreteState(self._est, np.asarray(health, dtype=float))
        context.SetDiscreteState(self._pending, np.array([np.nan]))
        context.SetDiscreteState(self._sw, np.array([float(switch_time)]))
        context.SetDiscreteState(self._rec, np.array([np.nan, 0.0, 0, 0, 0, 0]))

    def _decided(self, true):
        """The reported health: below h* a rotor is lost (0)."""
        return np.array([0.0 if h < self.hstar else h for h in true])

    def _update(self, context, discrete_state):
        # Lists, not numpy: this runs at every controller sample.
        true = self._in.Eval(context).tolist()
        est = context.get_discrete_state(self._est).get_value().tolist()
        pending = context.get_discrete_state(self._pending).get_value()[0]
        if true == est:
            if pending == pending:  # a change that reverted: nothing pending
                discrete_state.get_mutable_vector(self._pending).SetFromVector(
                    np.array([np.nan]))
                return EventStatus.Succeeded()
            return EventStatus.DidNothing()  # the state carries over
        t = context.get_time()
        if pending != pending:  # NaN: a new change
            discrete_state.get_mutable_vector(self._pending).SetFromVector(np.array([t]))
            pending = t
        if t >= pending + self.delay - 1e-12:
            det = self._decided(true)
            old = context.get_discrete_state(self._h).get_value().tolist()
            if lost_rotors(det.tolist()) != lost_rotors(old):
                discrete_state.get_mutable_vector(self._sw).SetFromVector(np.array([t]))
            rec = context.get_discrete_state(self._rec).get_value().copy()
            rec[0] = t if rec[0] != rec[0] else rec[0]
            rec[1] += 1
            rec[2:6] = np.maximum(rec[2:6], np.array(true) < 1.0)
            discrete_state.get_mutable_vector(self._rec).SetFromVector(rec)
            discrete_state.get_mutable_vector(self._h).SetFromVector(det)
            discrete_state.get_mutable_vector(self._est).SetFromVector(np.array(true))
            discrete_state.get_mutable_vector(self._pending).SetFromVector(np.array([np.nan]))
        return EventStatus.Succeeded()
