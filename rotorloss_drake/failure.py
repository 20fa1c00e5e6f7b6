"""A source system that schedules rotor failures onto ``rotor_health``."""


import dataclasses as dc
from typing import List

import numpy as np
from pydrake.systems.framework import EventStatus, LeafSystem


@dc.dataclass
class RotorFailure:
    """One failure event: ``rotors`` (numbers 1-4) take ``health`` from ``time``."""

    # Rotor numbers 1-4 that fail.
    rotors: List[int] = dc.field(default_factory=list)
    # Simulation time at which they fail [s].
    time: float = 0.0
    # Health after the event, in [0, 1] (0 = propeller lost).
    health: float = 0.0


def parse_rotor_set(failed) -> tuple:
    """Validate a set of rotor numbers (1-4, distinct) and return it sorted.

    Accepts an iterable of ints or a comma list such as ``"2,4"``.  Raises
    ValueError naming the bad value and what is allowed.
    """
    if isinstance(failed, str):
        parts = [p.strip() for p in failed.split(",") if p.strip()]
        out = []
        for p in parts:
            try:
                out.append(int(p))
            except ValueError:
                raise ValueError(f"rotor number {p!r} is not an integer: rotors are numbered 1-4")
        failed = out
    failed = list(failed)
    for r in failed:
        if not isinstance(r, (int, np.integer)) or not 1 <= int(r) <= 4:
            raise ValueError(f"rotor number {r!r} is out of range: rotors are numbered 1-4")
    if len(set(failed)) != len(failed):
        raise ValueError(f"rotor set {failed} repeats a rotor: list each rotor 1-4 at most once")
    if len(failed) == 4:
        raise ValueError("all four rotors lost: nothing can fly; at most 3 of rotors 1-4 may fail")
    return tuple(sorted(int(r) for r in failed))


class FailureSchedule(LeafSystem):
    """Outputs per-rotor health (4) that changes at scheduled times.

    .. pydrake_system::

        name: FailureSchedule
        input_ports:
        - health_command (optional)
        output_ports:
        - rotor_health

    The health is discrete state, changed by an event exactly at each failure
    time, so the integrator never straddles the discontinuity.  An
    initialisation event applies every failure at or before the start time.

    With ``command_input``, the optional ``health_command`` input (4, in
    [0, 1]) lowers the health from outside the diagram: ``rotor_health`` is
    the elementwise minimum of the scheduled health and the command (an
    unconnected, unfixed command: all ones).  The live view feeds the
    browser's "Fail rotor k" through it (a fixed value set between
    ``AdvanceTo`` calls invalidates what depends on it, as a discrete
    event's would).
    """

    _PERIOD = 1.0e9  # [s] one-shot events: the period is never reached.

    def __init__(self, failures: List[RotorFailure] | None = None, command_input: bool = False):
        super().__init__()
        # Validated copies: the caller's RotorFailure objects are left as given.
        self.failures = [dc.replace(f, rotors=list(parse_rotor_set(f.rotors)) if f.rotors else [])
                         for f in (failures or [])]
        for f in self.failures:
            if not 0.0 <= f.health <= 1.0:
                raise ValueError(f"failure health {f.health!r} is outside [0, 1]")
            if f.time < 0.0:
                raise ValueError(f"failure time {f.time!r} s is negative: must be >= 0")
        self._health_index = self.DeclareDiscreteState(np.ones(4))
        if command_input:
            self._command = self.DeclareVectorInputPort("health_command", 4)
            self.DeclareVectorOutputPort("rotor_health", 4, self._commanded_health,
                                         {self.xd_ticket(), self._command.ticket()})
        else:
            self._command = None
            self.DeclareStateOutputPort("rotor_health", self._health_index)
        self.DeclareInitializationDiscreteUpdateEvent(self._on_init)
        for t in sorted({f.time for f in self.failures}):
            if t > 0.0:
                self.DeclarePeriodicDiscreteUpdateEvent(self._PERIOD, t, self._on_event)

    def health_at(self, t: float) -> np.ndarray:
        """The scheduled health vector at time ``t`` [s]."""
        h = np.ones(4)
        for f in sorted(self.failures, key=lambda f: f.time):
            if f.time <= t:
                for r in f.rotors:
                    h[r - 1] = f.health
        return h

    def _on_init(self, context, discrete_state):
        discrete_state.set_value(self._health_index, self.health_at(context.get_time()))
        return EventStatus.Succeeded()

    def _on_event(self, context, discrete_state):
        # The event fires at the failure time; time has reached it.
        discrete_state.set_value(self._health_index, self.health_at(context.get_time() + 1e-12))
        return EventStatus.Succeeded()

    def _commanded_health(self, context, output):
        h = context.get_discrete_state(self._health_index).get_value()
        if self._command.HasValue(context):
            h = np.minimum(h, np.clip(self._command.Eval(context), 0.0, 1.0))
        output.SetFromVector(h)
