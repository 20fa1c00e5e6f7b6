"""The switch between the controllers of the failure cases."""

from pydrake.systems.framework import LeafSystem

from ..failure_cases import FailureCase, lost_rotors, port_label


class ControllerSwitch(LeafSystem):
    """Passes on the rotor-speed command of the controller matching the
    detected failure.  Only the selected input is evaluated (Drake pulls
    inputs lazily), so idle controllers cost nothing.

    .. pydrake_system::

        name: ControllerSwitch
        input_ports:
        - detected_health
        - rotor_speed_command_<case> (one per case)
        - saturation_<case> (one per case)
        output_ports:
        - rotor_speed_command
        - saturation
    """

    def __init__(self, cases):
        """``cases``: lost-rotor tuples, () for the nominal controller."""
        super().__init__()
        self._health = self.DeclareVectorInputPort("detected_health", 4)
        self._cmd = {}
        self._sat = {}
        for case in cases:
            label = port_label(case)
            self._cmd[tuple(case)] = self.DeclareVectorInputPort(f"rotor_speed_command_{label}", 4)
            self._sat[tuple(case)] = self.DeclareVectorInputPort(f"saturation_{label}", 4)
        self.DeclareVectorOutputPort("rotor_speed_command", 4, self._calc_cmd)
        self.DeclareVectorOutputPort("saturation", 4, self._calc_sat)

    def active_case(self, context) -> tuple:
        case = lost_rotors(self._health.Eval(context).tolist())
        if case not in self._cmd:
            known = ", ".join(FailureCase(c).label() for c in self._cmd)
            raise RuntimeError(f"no controller for lost rotors {case} in this diagram "
                               f"(it has: {known})")
        return case

    def _calc_cmd(self, context, output):
        output.SetFromVector(self._cmd[self.active_case(context)].Eval(context))

    def _calc_sat(self, context, output):
        output.SetFromVector(self._sat[self.active_case(context)].Eval(context))
