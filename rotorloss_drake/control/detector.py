"""Failure detection after a delay."""

import numpy as np
from pydrake.systems.framework import EventStatus, LeafSystem

from ..failure_cases import lost_rotors


class OracleState:
    """The oracle's discrete state, output ports and :meth:`set_detected`,
    for the systems that run its rule (:func:`oracle_update`):
    :class:`FailureDetector` and the fused controller's oracle
    (:class:`~.fused_controller.FusedController`).  Output ports
    ``detected_health`` (4), ``switch_time`` (1) [s] (NEVER: none),
    ``estimated_health`` (4) and ``decision_record`` (6)."""

    NEVER = -1.0e9  # [s] switch time meaning "long ago": schedules are complete

    def _declare_oracle(self, delay: float, hstar: float) -> None:
        if delay < 0:
            raise ValueError(f"detection delay {delay!r} s is negative: must be >= 0")
        self.delay = float(delay)
        self.hstar = float(hstar)
        self._h = self.DeclareDiscreteState(np.ones(4))
        self._pending = self.DeclareDiscreteState(np.array([np.nan]))
        self._sw = self.DeclareDiscreteState(np.array([self.NEVER]))
        self._est = self.DeclareDiscreteState(np.ones(4))
        self._rec = self.DeclareDiscreteState(np.array([np.nan, 0.0, 0, 0, 0, 0]))
        self._groups = (self._h, self._pending, self._sw, self._est, self._rec)
        self.DeclareStateOutputPort("detected_health", self._h)
        self.DeclareStateOutputPort("switch_time", self._sw)
        self.DeclareStateOutputPort("estimated_health", self._est)
        self.DeclareStateOutputPort("decision_record", self._rec)

    def set_detected(self, context, health, switch_time=NEVER):
        """Start with ``health`` already detected (e.g. a planner's FLY)."""
        context.SetDiscreteState(self._h, self._decided(np.asarray(health, dtype=float)))
        context.SetDiscreteState(self._est, np.asarray(health, dtype=float))
        context.SetDiscreteState(self._pending, np.array([np.nan]))
        context.SetDiscreteState(self._sw, np.array([float(switch_time)]))
        context.SetDiscreteState(self._rec, np.array([np.nan, 0.0, 0, 0, 0, 0]))

    def _decided(self, true):
        """The reported health: below h* a rotor is lost (0)."""
        return np.array(decided(true, self.hstar))


class FailureDetector(OracleState, LeafSystem):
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

    def __init__(self, delay: float, period: float = 0.0, hstar: float = 0.0):
        super().__init__()
        self._in = self.DeclareVectorInputPort("rotor_health", 4)
        self._declare_oracle(delay, hstar)
        if period > 0:
            self.DeclarePeriodicDiscreteUpdateEvent(period, 0.0, self._update)
        else:
            self.DeclarePerStepDiscreteUpdateEvent(self._update)

    def _update(self, context, discrete_state):
        # Lists, not numpy: this runs at every controller sample.
        return oracle_update(context, discrete_state, self._in.Eval(context).tolist(),
                             self._groups, self.delay, self.hstar)


def oracle_update(context, discrete_state, true, groups, delay: float, hstar: float):
    """The oracle's sample as a discrete update: ``true`` the rotor health (4,
    a list) at this sample, ``groups`` the indices of its discrete state
    groups (detected health, pending, switch time, estimated health,
    decision record).  Returns the update's EventStatus."""
    gh, gp, gs, ge, gr = groups
    est = context.get_discrete_state(ge).get_value().tolist()
    pending = context.get_discrete_state(gp).get_value()[0]
    if true == est and pending != pending:
        return EventStatus.DidNothing()  # the state carries over
    old = context.get_discrete_state(gh).get_value().tolist()
    t = context.get_time()
    pending, detection = oracle_sample(t, true, est, pending, old, delay, hstar)
    write_sample(context, discrete_state, groups, t, true, pending, detection)
    return EventStatus.Succeeded()


def write_sample(context, discrete_state, groups, t: float, true, pending: float,
                 detection) -> None:
    """Write what :func:`oracle_sample` returned at time ``t`` [s] on the true
    health ``true`` into the oracle's state ``groups`` (as
    :func:`oracle_update`): the pending time and, at a decision, the
    reported and estimated health, the switch time and the record."""
    gh, gp, gs, ge, gr = groups
    discrete_state.get_mutable_vector(gp).SetFromVector(np.array([pending]))
    if detection is not None:
        det, switched = detection
        if switched:
            discrete_state.get_mutable_vector(gs).SetFromVector(np.array([t]))
        rec = context.get_discrete_state(gr).get_value()
        discrete_state.get_mutable_vector(gr).SetFromVector(recorded(rec, t, true))
        discrete_state.get_mutable_vector(gh).SetFromVector(np.array(det))
        discrete_state.get_mutable_vector(ge).SetFromVector(np.array(true))


def decided(true, hstar: float) -> list:
    """The reported health (list): a rotor below h* ``hstar`` is lost (0)."""
    return [0.0 if h < hstar else h for h in true]


def oracle_sample(t: float, true, est, pending: float, detected, delay: float,
                  hstar: float):
    """One sample of the oracle's rule at time ``t`` [s], on lists:
    ``true`` the rotor health (4) now, ``est`` the health last reported,
    ``pending`` the time a change was first seen (NaN: none), ``detected``
    the health reported.  Returns (``pending`` after the sample, None or
    (the health to report (4), whether the lost set changes)): a change is
    reported on the first sample at or after ``pending + delay``; a change
    that reverted before then leaves nothing pending.  Called by
    :class:`FailureDetector` and by the fused controller's oracle
    (:class:`~.fused_controller.FusedController`)."""
    if true == est:
        return float("nan"), None
    if pending != pending:  # NaN: a new change
        pending = t
    if t >= pending + delay - 1e-12:
        det = decided(true, hstar)
        return float("nan"), (det, lost_rotors(det) != lost_rotors(list(detected)))
    return pending, None


def recorded(rec, t: float, true) -> np.ndarray:
    """The decision record (6) after a decision at ``t`` [s] on the true
    health ``true`` (4): the first decision time, the count, and per rotor
    1 if it was ever reported below 1."""
    rec = np.array(rec, dtype=float)
    rec[0] = t if rec[0] != rec[0] else rec[0]
    rec[1] += 1
    rec[2:6] = np.maximum(rec[2:6], np.array(true) < 1.0)
    return rec
