"""The measured state the flight controller flies on: motion capture, gyro
and rotor-speed telemetry, each sampled at its rate with seeded noise.

Noise comes from Drake's ``RandomSource`` (Gaussian, one per sensor, at the
sensor's sampling interval), seeded from ``sensors.seed`` on every flight's
context (:func:`seed_sensors`), so a seed reproduces a run exactly.  The
true state reaches each sensor through Drake's ``ZeroOrderHold`` at that
sensor's rate; :class:`MeasuredState` composes the 17-vector the
controllers read in place of the true state.
"""

import math

import numpy as np
from pydrake.common import RandomDistribution, RandomGenerator
from pydrake.systems.framework import LeafSystem
from pydrake.systems.primitives import RandomSource, ZeroOrderHold

from .params import SensorParams

_SIZES = {"gyro": 3, "mocap": 9, "telemetry": 4}


class MeasuredState(LeafSystem):
    """p_W, v_W and q_WB from motion capture, w_B from the gyro (with its
    bias), rotor speeds from telemetry: the plant's 17-state layout.

    .. pydrake_system::

        name: MeasuredState
        input_ports:
        - state_mocap
        - state_gyro
        - state_telemetry
        - gyro_noise
        - mocap_noise
        - telemetry_noise
        output_ports:
        - measured_state

    ``state_<sensor>`` (17): the true state held at that sensor's rate;
    ``<sensor>_noise``: standard normal samples (3, 9, 4), scaled here by
    the configured standard deviations.  The attitude error is a rotation
    by the 3 attitude noise samples [rad], in the body frame.
    """

    def __init__(self, params: SensorParams, gyro_bias):
        super().__init__()
        self.params = params
        self.gyro_bias = [float(b) for b in gyro_bias]
        self._mocap = self.DeclareVectorInputPort("state_mocap", 17)
        self._gyro = self.DeclareVectorInputPort("state_gyro", 17)
        self._tele = self.DeclareVectorInputPort("state_telemetry", 17)
        self._n = {k: self.DeclareVectorInputPort(f"{k}_noise", n) for k, n in _SIZES.items()}
        self.DeclareVectorOutputPort("measured_state", 17, self._calc)

    def _calc(self, context, output):
        p = self.params
        xm = self._mocap.Eval(context).tolist()
        xg = self._gyro.Eval(context).tolist()
        xt = self._tele.Eval(context).tolist()
        nm = self._n["mocap"].Eval(context).tolist()
        ng = self._n["gyro"].Eval(context).tolist()
        nt = self._n["telemetry"].Eval(context).tolist()
        sp, sv, sa = p.position_noise_std, p.velocity_noise_std, p.attitude_noise_std
        out = [xm[i] + sp * nm[i] for i in range(3)] + \
              [xm[3 + i] + sv * nm[3 + i] for i in range(3)]
        # q (x) dq, dq the rotation by the attitude noise vector (body frame).
        a = [sa * nm[6 + i] for i in range(3)]
        th = math.sqrt(a[0] * a[0] + a[1] * a[1] + a[2] * a[2])
        s = math.sin(th / 2) / th if th > 1e-12 else 0.5
        dw, dx, dy, dz = math.cos(th / 2), s * a[0], s * a[1], s * a[2]
        w, x, y, z = xm[6:10]
        out += [w * dw - x * dx - y * dy - z * dz, w * dx + x * dw + y * dz - z * dy,
                w * dy - x * dz + y * dw + z * dx, w * dz + x * dy - y * dx + z * dw]
        sg = p.gyro_noise_std
        out += [xg[10 + i] + self.gyro_bias[i] + sg * ng[i] for i in range(3)]
        so = p.rotor_speed_noise_std
        out += [xt[13 + i] + so * nt[i] for i in range(4)]
        output.SetFromVector(np.array(out))


def _seed(seed: int, i: int) -> int:
    return int(np.random.SeedSequence([int(seed), i]).generate_state(1)[0])


def add_sensors(builder, state_port, params: SensorParams):
    """Add the sensors to ``builder`` on the plant's ``state_port``; returns
    (the MeasuredState system, its noise sources in seeding order)."""
    gyro_bias = np.random.default_rng(_seed(params.seed, 99)).normal(
        0.0, params.gyro_bias_std, 3) if params.gyro_bias_std > 0 else np.zeros(3)
    meas = builder.AddNamedSystem("measured_state", MeasuredState(params, gyro_bias))
    rates = {"mocap": params.mocap_rate_hz, "gyro": params.imu_rate_hz,
             "telemetry": params.telemetry_rate_hz}
    sources = []
    for name, rate in rates.items():
        hold = builder.AddNamedSystem(f"{name}_sample", ZeroOrderHold(1.0 / rate, 17))
        builder.Connect(state_port, hold.get_input_port())
        builder.Connect(hold.get_output_port(), meas.GetInputPort(f"state_{name}"))
        src = builder.AddNamedSystem(f"{name}_noise", RandomSource(
            RandomDistribution.kGaussian, _SIZES[name], 1.0 / rate))
        builder.Connect(src.get_output_port(), meas.GetInputPort(f"{name}_noise"))
        sources.append((src, hold))
    return meas, sources


def seed_sensors(root_context, meas, sources, params: SensorParams, state) -> None:
    """Seed every noise source from ``sensors.seed`` and start each sample
    hold at ``state`` (17): the same seed gives the same flight."""
    for i, (src, hold) in enumerate(sources):
        src.SetRandomContext(src.GetMyMutableContextFromRoot(root_context),
                             RandomGenerator(_seed(params.seed, i)))
        hold.SetVectorState(hold.GetMyMutableContextFromRoot(root_context),
                            np.asarray(state, dtype=float))
