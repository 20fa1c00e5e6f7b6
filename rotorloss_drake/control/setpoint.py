"""A settable position setpoint (a named source, unlike ConstantVectorSource's y0)."""

import numpy as np
from pydrake.systems.framework import LeafSystem


class PositionSetpoint(LeafSystem):
    """Outputs the desired position p_W [m], held as discrete state so that a
    planner can move it between flights without rebuilding the diagram.

    .. pydrake_system::

        name: PositionSetpoint
        input_ports:
        - position_command (optional)
        output_ports:
        - position_desired
        - yaw_desired

    ``yaw_desired`` [rad] is the four-rotor controller's heading, constant.
    With ``command_input``, the optional ``position_command`` input (3, p_W
    [m]) is the set-point whenever it has a value (connected or fixed); the
    held position otherwise.  The live view's goal and plan reach the flight
    through it.
    """

    def __init__(self, position=(0.0, 0.0, 3.0), yaw_desired: float = 0.0,
                 command_input: bool = False):
        super().__init__()
        self._idx = self.DeclareDiscreteState(np.asarray(position, dtype=float))
        self._yaw = self.DeclareDiscreteState(np.array([float(yaw_desired)]))
        if command_input:
            self._command = self.DeclareVectorInputPort("position_command", 3)
            self.DeclareVectorOutputPort("position_desired", 3, self._commanded,
                                         {self.xd_ticket(), self._command.ticket()})
        else:
            self._command = None
            self.DeclareStateOutputPort("position_desired", self._idx)
        self.DeclareStateOutputPort("yaw_desired", self._yaw)

    def _commanded(self, context, output):
        if self._command.HasValue(context):
            output.SetFromVector(self._command.Eval(context))
        else:
            output.SetFromVector(context.get_discrete_state(self._idx).get_value())

    def set_position(self, context, position):
        context.SetDiscreteState(self._idx, np.asarray(position, dtype=float))
