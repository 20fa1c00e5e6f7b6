"""N oracle failure detectors in one Drake system (the same decision rule)."""

import numpy as np
from pydrake.systems.framework import EventStatus, LeafSystem

from ..control.detector import FailureDetector


class BatchedOracleDetector(LeafSystem):
    """N copies of :class:`~rotorloss_drake.control.detector.FailureDetector`
    (the oracle), vehicle j with its own ``delays[j]`` [s]: updated every
    ``period`` s, each reports its vehicle's true health once a change has
    been pending for its delay, a health below ``hstar`` as 0.

    .. pydrake_system::

        name: BatchedOracleDetector
        input_ports:
        - rotor_health
        output_ports:
        - detected_health
        - switch_time
        - decision_record

    ``rotor_health``, ``detected_health`` (4 N), component-major;
    ``switch_time`` (N) [s] (FailureDetector.NEVER: none yet);
    ``decision_record`` (6 N): per vehicle the first decision time [s]
    (NaN: none), the number of decisions and, per rotor, 1 if it was ever
    reported below 1 (the single system's record).
    """

    def __init__(self, delays, period: float, hstar: float = 0.0):
        super().__init__()
        self.delays = np.asarray(delays, float).reshape(-1)
        if np.any(self.delays < 0):
            raise ValueError(f"detection delays {self.delays.tolist()} s: must be >= 0")
        if not period > 0:
            raise ValueError(f"controller period {period!r} s: a batch flies the sampled-data "
                             "controller only (controller.rate_hz > 0)")
        self.n = n = len(self.delays)
        self.hstar = float(hstar)
        self._in = self.DeclareVectorInputPort("rotor_health", 4 * n)
        self._h = self.DeclareDiscreteState(np.ones(4 * n))
        self._est = self.DeclareDiscreteState(np.ones(4 * n))
        self._pending = self.DeclareDiscreteState(np.full(n, np.nan))
        self._sw = self.DeclareDiscreteState(np.full(n, FailureDetector.NEVER))
        rec = np.zeros((6, n))
        rec[0] = np.nan
        self._rec = self.DeclareDiscreteState(rec.ravel())
        self.DeclareStateOutputPort("detected_health", self._h)
        self.DeclareStateOutputPort("switch_time", self._sw)
        self.DeclareStateOutputPort("decision_record", self._rec)
        self.DeclarePeriodicDiscreteUpdateEvent(float(period), 0.0, self._update)

    def _update(self, context, discrete_state):
        n = self.n
        true = self._in.Eval(context).reshape(4, n)
        est = context.get_discrete_state(self._est).get_value().reshape(4, n)
        changed = np.any(true != est, axis=0)
        pending = context.get_discrete_state(self._pending).get_value().copy()
        if not changed.any() and np.all(np.isnan(pending)):
            return EventStatus.DidNothing()  # the state carries over
        t = context.get_time()
        pending[~changed] = np.nan  # a change that reverted: nothing pending
        new = changed & np.isnan(pending)
        pending[new] = t
        due = changed & (t >= pending + self.delays - 1e-12)
        if due.any():
            det_old = context.get_discrete_state(self._h).get_value().reshape(4, n)
            det = np.where(true < self.hstar, 0.0, true)
            lost_new, lost_old = det <= 0.0, det_old <= 0.0
            switched = due & np.any(lost_new != lost_old, axis=0)
            sw = context.get_discrete_state(self._sw).get_value().copy()
            sw[switched] = t
            rec = context.get_discrete_state(self._rec).get_value().reshape(6, n).copy()
            rec[0] = np.where(due & np.isnan(rec[0]), t, rec[0])
            rec[1] += due
            rec[2:6] = np.where(due[None, :], np.maximum(rec[2:6], true < 1.0), rec[2:6])
            discrete_state.set_value(self._sw, sw)
            discrete_state.set_value(self._rec, rec.ravel())
            discrete_state.set_value(self._h, np.where(due[None, :], det, det_old).ravel())
            discrete_state.set_value(self._est, np.where(due[None, :], true, est).ravel())
            pending[due] = np.nan
        discrete_state.set_value(self._pending, pending)
        return EventStatus.Succeeded()
