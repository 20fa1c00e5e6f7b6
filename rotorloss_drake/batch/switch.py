"""N controller switches in one Drake system: four rotors until a vehicle's loss is detected."""

import numpy as np
from pydrake.systems.framework import LeafSystem

from ..failure_cases import FailureCase


class BatchedSwitch(LeafSystem):
    """N copies of :class:`~rotorloss_drake.control.switch.ControllerSwitch`
    between two cases, the four-rotor controller and the one of lost rotors
    ``failed``: each vehicle passes on the command and saturation of the
    case its ``detected_health`` says (a set that is neither raises, as the
    single switch does for a case it has no controller for).

    .. pydrake_system::

        name: BatchedSwitch
        input_ports:
        - detected_health
        - rotor_speed_command_nominal
        - saturation_nominal
        - rotor_speed_command_failed
        - saturation_failed
        output_ports:
        - rotor_speed_command
        - saturation

    Every port has 4 N entries, component-major.
    """

    def __init__(self, failed, n: int):
        super().__init__()
        self.failed = tuple(sorted(failed))
        if not self.failed:
            raise ValueError("a batched switch needs a lost-rotor set to switch to")
        self.n = n = int(n)
        self._health = self.DeclareVectorInputPort("detected_health", 4 * n)
        self._in = {}
        for which in ("nominal", "failed"):
            self._in[which] = (self.DeclareVectorInputPort(f"rotor_speed_command_{which}", 4 * n),
                               self.DeclareVectorInputPort(f"saturation_{which}", 4 * n))
        self._want = np.zeros((4, 1), bool)
        self._want[[r - 1 for r in self.failed]] = True
        self.DeclareVectorOutputPort("rotor_speed_command", 4 * n,
                                     lambda c, o: self._select(c, o, 0))
        self.DeclareVectorOutputPort("saturation", 4 * n, lambda c, o: self._select(c, o, 1))

    def switched(self, context) -> np.ndarray:
        """(N,) True where the vehicle flies the controller of ``failed``."""
        lost = self._health.Eval(context).reshape(4, self.n) <= 0.0
        none = ~lost.any(axis=0)
        case = np.all(lost == self._want, axis=0)
        bad = ~(none | case)
        if bad.any():
            j = int(np.flatnonzero(bad)[0])
            seen = tuple(int(i) + 1 for i in np.flatnonzero(lost[:, j]))
            raise RuntimeError(f"no controller for lost rotors {seen} (vehicle {j}) in this "
                               f"batch (it has: four rotors, {FailureCase(self.failed).label()})")
        return case

    def _select(self, context, output, k):
        sw = self.switched(context)
        if not sw.any():
            output.SetFromVector(self._in["nominal"][k].Eval(context))
        elif sw.all():
            output.SetFromVector(self._in["failed"][k].Eval(context))
        else:
            a = self._in["nominal"][k].Eval(context).reshape(4, self.n)
            b = self._in["failed"][k].Eval(context).reshape(4, self.n)
            output.SetFromVector(np.where(sw[None, :], b, a).ravel())
