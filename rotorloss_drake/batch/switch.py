"""N controller switches in one Drake system: four rotors until a vehicle's loss is detected."""

import numpy as np
from pydrake.systems.framework import LeafSystem

from ..failure_cases import FailureCase, port_label


def lost_codes(health, n: int) -> np.ndarray:
    """(N,) the lost-rotor pattern of each vehicle's ``health`` (4 N,
    component-major): bit i set when rotor i + 1 is lost (health <= 0)."""
    lost = np.asarray(health).reshape(4, n) <= 0.0
    return lost[0] + 2 * lost[1] + 4 * lost[2] + 8 * lost[3]


def code_of(failed) -> int:
    """The :func:`lost_codes` pattern of a lost-rotor set."""
    return sum(1 << (r - 1) for r in failed)


class BatchedSwitch(LeafSystem):
    """N copies of :class:`~rotorloss_drake.control.switch.ControllerSwitch`
    over the same ``cases`` (lost-rotor tuples, () the four-rotor
    controller): each vehicle passes on the command and saturation of the
    case its ``detected_health`` says (a set it has no controller for
    raises, as the single switch does).

    .. pydrake_system::

        name: BatchedSwitch
        input_ports:
        - detected_health
        - rotor_speed_command_<case> (one per case)
        - saturation_<case> (one per case)
        output_ports:
        - rotor_speed_command
        - saturation

    Every port has 4 N entries, component-major.
    """

    def __init__(self, cases, n: int):
        super().__init__()
        self.cases = [tuple(sorted(c)) for c in cases]
        self.n = n = int(n)
        self._health = self.DeclareVectorInputPort("detected_health", 4 * n)
        self._in = {}
        for c in self.cases:
            label = port_label(c)
            self._in[code_of(c)] = (
                self.DeclareVectorInputPort(f"rotor_speed_command_{label}", 4 * n),
                self.DeclareVectorInputPort(f"saturation_{label}", 4 * n))
        self.DeclareVectorOutputPort("rotor_speed_command", 4 * n,
                                     lambda c, o: self._select(c, o, 0))
        self.DeclareVectorOutputPort("saturation", 4 * n, lambda c, o: self._select(c, o, 1))

    def codes(self, context) -> np.ndarray:
        """(N,) the :func:`lost_codes` of the case each vehicle flies."""
        code = lost_codes(self._health.Eval(context), self.n)
        bad = [int(k) for k in np.unique(code) if int(k) not in self._in]
        if bad:
            j = int(np.flatnonzero(code == bad[0])[0])
            seen = tuple(i + 1 for i in range(4) if bad[0] >> i & 1)
            known = ", ".join(FailureCase(c).label() for c in self.cases)
            raise RuntimeError(f"no controller for lost rotors {seen} (vehicle {j}) in this "
                               f"batch (it has: {known})")
        return code

    def active_case(self, context, j: int) -> tuple:
        """The lost rotors whose controller vehicle ``j`` flies."""
        k = int(self.codes(context)[j])
        return tuple(i + 1 for i in range(4) if k >> i & 1)

    def _select(self, context, output, k):
        code = self.codes(context)
        first = int(code[0])
        if np.all(code == first):  # one case for all: only its controller is evaluated
            output.SetFromVector(self._in[first][k].Eval(context))
            return
        out = np.empty((4, self.n))
        for c in np.unique(code):
            js = code == c
            out[:, js] = self._in[int(c)][k].Eval(context).reshape(4, self.n)[:, js]
        output.SetFromVector(out.ravel())
