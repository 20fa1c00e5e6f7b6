"""The rotor-loss quadrotor plant as a scalar-generic Drake LeafSystem."""

from __future__ import annotations

import sys

import numpy as np
from pydrake.systems.framework import BasicVector_, LeafSystem_
from pydrake.systems.scalar_conversion import TemplateSystem

from . import (
    codegen,
    drake_compat,  # noqa: F401  (pydrake's template scope without inspect.stack)
    dynamics,
)
from .params import VehicleParams


@TemplateSystem.define("RotorLossQuadrotor_", scope=sys.modules[__name__])  # no stack walk
def RotorLossQuadrotor_(T):
    """Newton-Euler quadrotor with gyroscopic rotor term, yaw and translational
    drag, first-order motors with speed limits, and per-rotor health.

    .. pydrake_system::

        name: RotorLossQuadrotor
        input_ports:
        - rotor_speed_command
        - rotor_health
        output_ports:
        - state
        - specific_force

    - ``rotor_speed_command`` (4) [rad/s]: commanded rotor speeds; the motors
      saturate them to [0, max_rotor_speed] and follow with a first-order lag.
    - ``rotor_health`` (4) in [0, 1]: 1 healthy, 0 propeller lost (no thrust,
      no drag torque, no rotor inertia, spins down).  Unconnected = healthy.
    - ``state`` (17): p_W [m], v_W [m/s], q_WB (w, x, y, z), w_B [rad/s],
      actual rotor speeds [rad/s]; see :mod:`rotorloss_drake.dynamics`.
    - ``specific_force`` (3) [m/s^2]: what an accelerometer at the centre
      of mass reads, in B (thrust and drag over mass; no gravity).
    """

    class Impl(LeafSystem_[T]):
        def _construct(self, vehicle: VehicleParams | None = None, converter=None,
                       compiled: bool = False):
            """``compiled``: the float derivative by the kernel generated from
            dynamics.plant_derivatives (:mod:`rotorloss_drake.codegen`; needs
            numba and SymPy)."""
            LeafSystem_[T].__init__(self, converter)
            self.vehicle = vehicle if vehicle is not None else VehicleParams()
            self.vehicle.validate()
            self._geo = dynamics.RotorGeometry(self.vehicle)
            self._kernel = None
            if compiled and T is float:
                self._kernel = codegen.kernels()[0]
                self._a = np.empty(codegen.WIDTH)
                self._a[codegen.INPUTS:] = codegen.parameters(self.vehicle)
            self._cmd_port = self.DeclareVectorInputPort("rotor_speed_command", 4)
            self._health_port = self.DeclareVectorInputPort("rotor_health", 4)
            x0 = dynamics.hover_state(self.vehicle)
            self._state_index = self.DeclareContinuousState(
                BasicVector_[T](np.array(x0)), num_q=0, num_v=0, num_z=dynamics.STATE_SIZE)
            self._state_out = self.DeclareStateOutputPort("state", self._state_index)
            self._force_out = self.DeclareVectorOutputPort(
                "specific_force", 3, self._calc_specific_force,
                prerequisites_of_calc={self.xc_ticket(),
                                       self._health_port.ticket()})
            self._xd = np.zeros(dynamics.STATE_SIZE)  # the float path's derivative buffer

        def _construct_copy(self, other, converter=None):
            Impl._construct(self, vehicle=other.vehicle, converter=converter)

        # Port handles -------------------------------------------------------
        def get_rotor_speed_command_input_port(self):
            return self._cmd_port

        def get_rotor_health_input_port(self):
            return self._health_port

        def get_state_output_port(self):
            return self._state_out

        def get_specific_force_output_port(self):
            return self._force_out

        # Dynamics -----------------------------------------------------------
        def _health(self, context):
            # Connected in every diagram of the tool: one Eval, no HasValue.
            try:
                return self._health_port.Eval(context).tolist()
            except RuntimeError:
                if self._health_port.HasValue(context):
                    raise
                return [1.0, 1.0, 1.0, 1.0]

        def DoCalcTimeDerivatives(self, context, derivatives):
            # Ports and state read once each, as lists (the float fast path
            # of dynamics).  The result goes back through an array buffer, not
            # a list: a Ctrl-C during pybind's list conversion would surface
            # as a TypeError instead of KeyboardInterrupt.
            v = context.get_continuous_state_vector()
            if self._kernel is not None:  # the same equations, compiled (codegen)
                a = self._a
                a[0:17] = v.get_value()
                a[17:21] = self._cmd_port.Eval(context)
                a[21:25] = self._health(context)
                self._kernel(a, self._xd)
                derivatives.SetFromVector(self._xd)
                return
            x = (v.get_value() if T is float else v.CopyToVector()).tolist()
            cmd = self._cmd_port.Eval(context).tolist()
            xd = dynamics.plant_derivatives(x, cmd, self._health(context), self.vehicle, self._geo)
            if T is float:
                self._xd[:] = xd
                derivatives.SetFromVector(self._xd)
            else:
                derivatives.SetFromVector(np.array(xd))

        def _calc_specific_force(self, context, output):
            v = context.get_continuous_state_vector()
            x = (v.get_value() if T is float else v.CopyToVector()).tolist()
            f = dynamics.specific_force(x, self._health(context), self.vehicle, self._geo)
            output.SetFromVector(np.array(f))

        def set_state(self, context, x):
            """Write a 17-vector into this plant's state in ``context``."""
            context.SetContinuousState(np.asarray(x))

    return Impl


RotorLossQuadrotor = RotorLossQuadrotor_[None]
