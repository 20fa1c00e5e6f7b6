"""Oracle test: with Jr = gamma = b = 0 our plant equals Drake's C++ QuadrotorPlant."""

import dataclasses as dc

import numpy as np
from pydrake.examples import QuadrotorPlant
from pydrake.math import RollPitchYaw

from rotorloss_drake import dynamics
from rotorloss_drake.params import VehicleParams
from rotorloss_drake.plant import RotorLossQuadrotor


def _stripped_vehicle():
    # Drake's QuadrotorPlant has no rotor inertia, yaw drag or translational
    # drag; its gravity is fixed at 9.81 m/s^2.
    return dc.replace(VehicleParams(), Jr=0.0, gamma_yaw=0.0, b_drag=[0.0, 0.0, 0.0])


def test_derivatives_match_drake_quadrotor_plant():
    vp = _stripped_vehicle()
    ours = RotorLossQuadrotor(vp)
    ours_ctx = ours.CreateDefaultContext()
    drake = QuadrotorPlant(vp.mass, vp.arm_length, np.diag([vp.Jxx, vp.Jyy, vp.Jzz]),
                           vp.k_thrust, vp.d_drag)
    drake_ctx = drake.CreateDefaultContext()
    rng = np.random.default_rng(20261213)
    for _ in range(50):
        pos = rng.uniform(-5, 5, 3)
        rpy = RollPitchYaw(rng.uniform([-1.2, -1.2, -3.0], [1.2, 1.2, 3.0]))
        vel = rng.uniform(-3, 3, 3)
        rpy_dot = rng.uniform(-5, 5, 3)
        rotor = rng.uniform(0.0, 900.0, 4)
        w_B = rpy.CalcAngularVelocityInChildFromRpyDt(rpy_dot)
        quat = rpy.ToQuaternion().wxyz()
        # Actual rotor speeds equal to the command: no motor lag at this instant.
        x = np.concatenate([pos, vel, quat, w_B, rotor])
        ours_ctx.SetContinuousState(x)
        ours.get_rotor_speed_command_input_port().FixValue(ours_ctx, rotor)
        xd = ours.EvalTimeDerivatives(ours_ctx).CopyToVector()

        drake_ctx.SetContinuousState(np.concatenate([pos, rpy.vector(), vel, rpy_dot]))
        drake.get_input_port(0).FixValue(drake_ctx, rotor**2)  # Drake's input is Omega^2
        dd = drake.EvalTimeDerivatives(drake_ctx).CopyToVector()

        np.testing.assert_allclose(xd[dynamics.POS], dd[0:3], atol=1e-9)
        np.testing.assert_allclose(xd[dynamics.VEL], dd[6:9], atol=1e-9)
        # Angular acceleration: map ours (alpha_B) to roll-pitch-yaw second derivatives.
        rpy_ddot = rpy.CalcRpyDDtFromAngularAccelInChild(rpy_dot, xd[dynamics.RATES])
        np.testing.assert_allclose(rpy_ddot, dd[9:12], rtol=1e-9, atol=1e-9)
        # Attitude kinematics: our quaternion rate equals the one implied by
        # rpy_dot (central difference of Drake's rpy -> quaternion map).
        h = 1e-6
        qp = RollPitchYaw(rpy.vector() + h * rpy_dot).ToQuaternion().wxyz()
        qm = RollPitchYaw(rpy.vector() - h * rpy_dot).ToQuaternion().wxyz()
        np.testing.assert_allclose(xd[dynamics.QUAT], (qp - qm) / (2 * h), atol=1e-7)
        # Rotor speeds at their command: no motor motion.
        np.testing.assert_allclose(xd[dynamics.ROTORS], 0.0, atol=1e-9)
