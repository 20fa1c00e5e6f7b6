"""Reduced-attitude model (n, w) as a scalar-generic Drake system.

The model is the plant's rotational dynamics (the same function,
:func:`rotorloss_drake.dynamics.body_rate_derivatives`) plus the kinematics
(6) of a world-fixed unit vector ``n`` seen in the body frame, ``n_dot = -w x n``.
Drake's ``Linearize`` differentiates it with AutoDiffXd about a relaxed-hover
equilibrium, where it is at rest (n stationary in B, w constant).
"""

import sys

import numpy as np
from pydrake.systems.framework import BasicVector_, LeafSystem_
from pydrake.systems.scalar_conversion import TemplateSystem

from . import (
    drake_compat,  # noqa: F401  (pydrake's template scope without inspect.stack)
    dynamics,
)
from .params import VehicleParams


@TemplateSystem.define("ReducedAttitudeModel_", scope=sys.modules[__name__])  # no stack walk
def ReducedAttitudeModel_(T):
    """State (6): n in B (unitless), w_B [rad/s].  Input ``rotor_speeds`` (4)
    [rad/s], the actual rotor speeds (the motor lag is left out of this design
    model).  The rotor health (4) is fixed at construction.

    .. pydrake_system::

        name: ReducedAttitudeModel
        input_ports:
        - rotor_speeds
        output_ports:
        - state
    """

    class Impl(LeafSystem_[T]):
        def _construct(self, vehicle=None, health=(1.0, 1.0, 1.0, 1.0), converter=None):
            LeafSystem_[T].__init__(self, converter)
            self.vehicle = vehicle if vehicle is not None else VehicleParams()
            self.health = [float(h) for h in health]
            self._geo = dynamics.RotorGeometry(self.vehicle)
            self._u = self.DeclareVectorInputPort("rotor_speeds", 4)
            idx = self.DeclareContinuousState(
                BasicVector_[T](np.array([0.0, 0.0, 1.0, 0.0, 0.0, 0.0])), 0, 0, 6)
            self.DeclareStateOutputPort("state", idx)

        def _construct_copy(self, other, converter=None):
            Impl._construct(self, other.vehicle, other.health, converter=converter)

        def DoCalcTimeDerivatives(self, context, derivatives):
            x = context.get_continuous_state_vector().CopyToVector().tolist()
            u = self._u.Eval(context).tolist()
            xd = dynamics.reduced_attitude_derivatives(x[0:3], x[3:6], u, self.health,
                                                       self.vehicle, self._geo)
            derivatives.get_mutable_vector().SetFromVector(np.array(xd))

    return Impl


ReducedAttitudeModel = ReducedAttitudeModel_[None]


def linearize_reduced_attitude(vehicle, health, n, omega_body, rotor_speeds, tol=1e-6):
    """(A, B) of the reduced model about (n, w, Omega), by Drake's autodiff.

    A is 6x6 over (n_x, n_y, n_z, p, q, r); B is 6x4 over the rotor speeds
    [per rad/s].  ``tol`` is the equilibrium check on the derivatives; None
    linearises about a point that is not an equilibrium (Drake's
    FirstOrderTaylorApproximation), e.g. a frozen instant of a spin-up.
    """
    from pydrake.systems.framework import OutputPortSelection
    from pydrake.systems.primitives import FirstOrderTaylorApproximation, Linearize

    model = ReducedAttitudeModel(vehicle, health)
    ctx = model.CreateDefaultContext()
    ctx.SetContinuousState(np.concatenate([n, omega_body]))
    model.get_input_port().FixValue(ctx, np.asarray(rotor_speeds, dtype=float))
    if tol is None:
        lin = FirstOrderTaylorApproximation(
            model, ctx, input_port_index=model.get_input_port().get_index(),
            output_port_index=OutputPortSelection.kNoOutput)
        return np.array(lin.A()), np.array(lin.B())
    lin = Linearize(model, ctx, input_port_index=model.get_input_port().get_index(),
                    output_port_index=OutputPortSelection.kNoOutput,
                    equilibrium_check_tolerance=tol)
    return np.array(lin.A()), np.array(lin.B())
