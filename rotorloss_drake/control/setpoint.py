"""A settable position setpoint (a named source, unlike ConstantVectorSource's y0)."""

import numpy as np
from pydrake.systems.framework import LeafSystem


class PositionSetpoint(LeafSystem):
    """Outputs the desired position p_W [m], held as discrete state so that a
    planner can move it between flights without rebuilding the diagram.

    .. pydrake_system::

        name: PositionSetpoint
        output_ports:
        - position_desired
        - yaw_desired

    ``yaw_desired`` [rad] is the four-rotor controller's heading, constant.
    """

    def __init__(self, position=(0.0, 0.0, 3.0), yaw_desired: float = 0.0):
        super().__init__()
        self._idx = self.DeclareDiscreteState(np.asarray(position, dtype=float))
        self._yaw = self.DeclareDiscreteState(np.array([float(yaw_desired)]))
        self.DeclareStateOutputPort("position_desired", self._idx)
        self.DeclareStateOutputPort("yaw_desired", self._yaw)

    def set_position(self, context, position):
        context.SetDiscreteState(self._idx, np.asarray(position, dtype=float))
