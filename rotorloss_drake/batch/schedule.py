"""N failure schedules in one Drake system: each vehicle loses its rotors at its own time."""

import numpy as np
from pydrake.systems.framework import EventStatus, LeafSystem

from ..failure import FailureSchedule


class BatchedFailureSchedule(LeafSystem):
    """N copies of :class:`~rotorloss_drake.failure.FailureSchedule` with one
    failure event each: vehicle j takes ``health[:, j]`` (4) from
    ``times[j]`` [s] (inf: never), exactly then (a discrete event at each
    distinct time, as the single system's).

    .. pydrake_system::

        name: BatchedFailureSchedule
        output_ports:
        - rotor_health

    ``rotor_health`` (4 N): component-major (entry ``i N + j``: rotor i of vehicle j).
    """

    def __init__(self, times, health):
        super().__init__()
        self.times = np.asarray(times, float).reshape(-1)
        self.n = n = len(self.times)
        self.health = np.asarray(health, float).reshape(4, n)
        if np.any(self.times < 0) or np.any(np.isnan(self.times)):
            raise ValueError(f"failure times {self.times.tolist()} s: must be >= 0")
        if np.any((self.health < 0) | (self.health > 1)):
            raise ValueError("failure health outside [0, 1]")
        self._h = self.DeclareDiscreteState(np.ones(4 * n))
        self.DeclareStateOutputPort("rotor_health", self._h)
        self.DeclareInitializationDiscreteUpdateEvent(self._on_event)
        for t in sorted({float(t) for t in self.times if 0.0 < t < np.inf}):
            self.DeclarePeriodicDiscreteUpdateEvent(FailureSchedule._PERIOD, t, self._on_event)

    def health_at(self, t: float) -> np.ndarray:
        """The scheduled health (4, N) at time ``t`` [s]."""
        return np.where(self.times[None, :] <= t, self.health, 1.0)

    def _on_event(self, context, discrete_state):
        discrete_state.set_value(self._h, self.health_at(context.get_time() + 1e-12).ravel())
        return EventStatus.Succeeded()
