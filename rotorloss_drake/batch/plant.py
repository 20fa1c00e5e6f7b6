"""N rotor-loss quadrotor plants in one Drake system (same dynamics source)."""

import copy
import dataclasses as dc

import numpy as np
from pydrake.systems.framework import BasicVector, LeafSystem

from .. import codegen, dynamics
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

    def __init__(self, vehicle: VehicleParams, n: int, vehicles=None, compiled: bool = False):
        """``vehicles``: N VehicleParams, one per vehicle, differing from
        ``vehicle`` only in the fields of :data:`PER_VEHICLE` (the campaign's
        mass, inertia and thrust-coefficient scales); None: all ``vehicle``.
        ``compiled``: the derivative by the kernel generated from the same
        function (:mod:`rotorloss_drake.codegen`), one call for all N."""
        super().__init__()
        if int(n) < 1:
            raise ValueError(f"batch size {n!r}: must be >= 1")
        self.vehicle = vehicle
        self.vehicle.validate()
        self.n = int(n)
        self._vp = vehicle if vehicles is None else stacked_vehicle(vehicle, vehicles, self.n)
        self._geo = dynamics.RotorGeometry(self._vp)
        self._kernel = None
        if compiled:
            self._kernel = codegen.kernels()[1]
            self._a = np.empty((codegen.WIDTH, self.n))
            p = codegen.parameters(self._vp)
            self._a[codegen.INPUTS:] = p if p.ndim == 2 else p[:, None]
            self._xd = np.empty((dynamics.STATE_SIZE, self.n))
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
        if self._kernel is not None:  # the same equations, compiled (codegen)
            a = self._a
            a[0:17] = x
            a[17:21] = cmd
            a[21:25] = h
            self._kernel(a, self._xd)
            derivatives.SetFromVector(self._xd.ravel())
            return
        xd = dynamics.plant_derivatives(list(x), list(cmd), list(h), self._vp, self._geo)
        derivatives.SetFromVector(np.concatenate(xd))


# The vehicle fields that may differ between the vehicles of one batch.
PER_VEHICLE = ("mass", "Jxx", "Jyy", "Jzz", "k_thrust")


def stacked_vehicle(vehicle: VehicleParams, vehicles, n: int) -> VehicleParams:
    """A copy of ``vehicle`` whose :data:`PER_VEHICLE` fields are (n,) arrays
    of those of ``vehicles`` (the dynamics are written on columns, so they
    read an array where they read a float).  Raises ValueError if a vehicle
    differs from ``vehicle`` in another field."""
    vehicles = list(vehicles)
    if len(vehicles) != n:
        raise ValueError(f"{len(vehicles)} vehicles for a batch of {n}")
    other = [f.name for f in dc.fields(VehicleParams) if f.name not in PER_VEHICLE]
    for j, v in enumerate(vehicles):
        bad = [k for k in other if getattr(v, k) != getattr(vehicle, k)]
        if bad:
            raise ValueError(f"vehicle {j} of the batch differs in {', '.join(bad)}: only "
                             f"{', '.join(PER_VEHICLE)} may differ between batched vehicles")
    out = copy.copy(vehicle)
    for k in PER_VEHICLE:
        setattr(out, k, np.array([float(getattr(v, k)) for v in vehicles]))
    return out
