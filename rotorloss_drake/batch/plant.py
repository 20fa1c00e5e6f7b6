"""N rotor-loss quadrotor plants in one Drake system (same dynamics source)."""

import numpy as np
from pydrake.systems.framework import BasicVector, LeafSystem

from .. import dynamics
from ..params import VehicleParams


class BatchedQuadrotor(LeafSystem):
    """N copies of :class:`~rotorloss_drake.plant.RotorLossQuadrotor`: the
    derivative is :func:`rotorloss_drake.dynamics.plant_derivatives` on
    arrays of the N vehicles.

    .. pydrake_system::

        name: BatchedQuadrotor
        input_ports:
        - rotor_speed_command
        - rotor_health
        output_ports:
        - state

    - ``rotor_speed_command`` (4 N) [rad/s] and ``rotor_health`` (4 N) in
      [0, 1], component-major (entry ``i N + j``: rotor i of vehicle j).
    - ``state`` (17 N): the 17 plant states (dynamics.py) of each vehicle,
      component-major.
    """

    def __init__(self, vehicle: VehicleParams, n: int):
        super().__init__()
        if int(n) < 1:
            raise ValueError(f"batch size {n!r}: must be >= 1")
        self.vehicle = vehicle
        self.vehicle.validate()
        self.n = int(n)
        self._geo = dynamics.RotorGeometry(vehicle)
        self._cmd = self.DeclareVectorInputPort("rotor_speed_command", 4 * self.n)
        self._health = self.DeclareVectorInputPort("rotor_health", 4 * self.n)
        x0 = np.repeat(np.array(dynamics.hover_state(vehicle))[:, None], self.n, axis=1)
        self._index = self.DeclareContinuousState(BasicVector(x0.ravel()), num_q=0, num_v=0,
                                                  num_z=dynamics.STATE_SIZE * self.n)
        self.DeclareStateOutputPort("state", self._index)

    def DoCalcTimeDerivatives(self, context, derivatives):
        n = self.n
        x = context.get_continuous_state_vector().get_value().reshape(dynamics.STATE_SIZE, n)
        cmd = self._cmd.Eval(context).reshape(4, n)
        h = self._health.Eval(context).reshape(4, n)
        xd = dynamics.plant_derivatives(list(x), list(cmd), list(h), self.vehicle, self._geo)
        derivatives.SetFromVector(np.concatenate(xd))
