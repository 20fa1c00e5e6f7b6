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

_SIZES = {"gyro": 3, "mocap": 9, "telemetry": 4, "accel": 3}


class MeasuredState(LeafSystem):
    """p_W, v_W and q_WB from motion capture, w_B from the gyro (with its
    bias), rotor speeds from telemetry: the plant's 17-state layout; and
    the accelerometer's specific force (with its bias).

    .. pydrake_system::

        name: MeasuredState
        input_ports:
        - state_mocap
        - state_gyro
        - state_telemetry (with telemetry)
        - specific_force_imu
        - gyro_noise
        - mocap_noise
        - telemetry_noise (with telemetry)
        - accel_noise
        output_ports:
        - measured_state
        - specific_force

    ``state_<sensor>`` (17): the true state held at that sensor's rate;
    ``specific_force_imu`` (3): the plant's specific force held at the IMU
    rate [m/s^2, B].  ``<sensor>_noise``: standard normal samples (3, 9,
    4, 3), scaled here by the configured standard deviations.  The attitude
    error is a rotation by the 3 attitude noise samples [rad], in the body
    frame.  Without telemetry the rotor speeds of ``measured_state`` are 0
    (nothing downstream reads them but the failure detector, which then
    does without).
    """

    def __init__(self, params: SensorParams, gyro_bias, accel_bias=(0.0, 0.0, 0.0)):
        super().__init__()
        self.params = params
        self.gyro_bias = [float(b) for b in gyro_bias]
        self.accel_bias = [float(b) for b in accel_bias]
        self._mocap = self.DeclareVectorInputPort("state_mocap", 17)
        self._gyro = self.DeclareVectorInputPort("state_gyro", 17)
        self._tele = (self.DeclareVectorInputPort("state_telemetry", 17)
                      if params.telemetry else None)
        self._sf = self.DeclareVectorInputPort("specific_force_imu", 3)
        self._n = {k: self.DeclareVectorInputPort(f"{k}_noise", n) for k, n in _SIZES.items()
                   if k != "telemetry" or params.telemetry}
        # Each output reads its input ports only (held samples and noise, all
        # discrete): without these prerequisites Drake recomputed
        # measured_state at every integrator stage (time changed), three
        # times per 500 Hz sample.
        def reads(*ports):
            return {self.input_port_ticket(q.get_index()) for q in ports if q is not None}
        self.DeclareVectorOutputPort(
            "measured_state", 17, self._calc,
            prerequisites_of_calc=reads(self._mocap, self._gyro, self._tele, self._n["mocap"],
                                        self._n["gyro"], self._n.get("telemetry")))
        self.DeclareVectorOutputPort("specific_force", 3, self._calc_force,
                                     prerequisites_of_calc=reads(self._sf, self._n["accel"]))

    def _calc_force(self, context, output):
        f = self._sf.Eval(context).tolist()
        n = self._n["accel"].Eval(context).tolist()
        sa, b = self.params.accel_noise_std, self.accel_bias
        output.SetFromVector(np.array([f[i] + b[i] + sa * n[i] for i in range(3)]))

    def _calc(self, context, output):
        p = self.params
        xm = self._mocap.Eval(context).tolist()
        xg = self._gyro.Eval(context).tolist()
        nm = self._n["mocap"].Eval(context).tolist()
        ng = self._n["gyro"].Eval(context).tolist()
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
        if self._tele is not None:
            xt = self._tele.Eval(context).tolist()
            nt = self._n["telemetry"].Eval(context).tolist()
            so = p.rotor_speed_noise_std
            out += [xt[13 + i] + so * nt[i] for i in range(4)]
        else:
            out += [0.0, 0.0, 0.0, 0.0]
        output.SetFromVector(np.array(out))


def _seed(seed: int, i: int, *more: int) -> int:
    return int(np.random.SeedSequence([int(seed), i, *more]).generate_state(1)[0])


def add_sensors(builder, state_port, params: SensorParams, force_port):
    """Add the sensors to ``builder`` on the plant's ``state_port`` and
    ``force_port`` (its specific force); returns (the MeasuredState system,
    its noise sources in seeding order)."""
    gyro_bias = np.random.default_rng(_seed(params.seed, 99)).normal(
        0.0, params.gyro_bias_std, 3) if params.gyro_bias_std > 0 else np.zeros(3)
    accel_bias = np.random.default_rng(_seed(params.seed, 98)).normal(
        0.0, params.accel_bias_std, 3) if params.accel_bias_std > 0 else np.zeros(3)
    meas = builder.AddNamedSystem("measured_state", MeasuredState(params, gyro_bias, accel_bias))
    rates = {"mocap": params.mocap_rate_hz, "gyro": params.imu_rate_hz}
    if params.telemetry:
        rates["telemetry"] = params.telemetry_rate_hz
    rates["accel"] = params.imu_rate_hz
    sources = []
    for name, rate in rates.items():
        if name == "accel":
            hold = builder.AddNamedSystem("accel_sample", ZeroOrderHold(1.0 / rate, 3))
            builder.Connect(force_port, hold.get_input_port())
            builder.Connect(hold.get_output_port(), meas.GetInputPort("specific_force_imu"))
            src = builder.AddNamedSystem("accel_noise", RandomSource(
                RandomDistribution.kGaussian, 3, 1.0 / rate))
            builder.Connect(src.get_output_port(), meas.GetInputPort("accel_noise"))
            sources.append((src, hold))
            continue
        hold = builder.AddNamedSystem(f"{name}_sample", ZeroOrderHold(1.0 / rate, 17))
        builder.Connect(state_port, hold.get_input_port())
        builder.Connect(hold.get_output_port(), meas.GetInputPort(f"state_{name}"))
        src = builder.AddNamedSystem(f"{name}_noise", RandomSource(
            RandomDistribution.kGaussian, _SIZES[name], 1.0 / rate))
        builder.Connect(src.get_output_port(), meas.GetInputPort(f"{name}_noise"))
        sources.append((src, hold))
    return meas, sources


def seed_sensors(root_context, meas, sources, params: SensorParams, state,
                 specific_force=None) -> None:
    """Seed every noise source from ``sensors.seed`` and start each sample
    hold at ``state`` (17) or, for the accelerometer, ``specific_force``
    (3; default: the hover's, g along z_B): the same seed gives the same
    flight.  Each sensor's stream is seeded by its name, so turning one
    sensor off leaves the others' noise unchanged.  A flight that starts
    after t = 0 (a mission's next segment, a new diagram) seeds its streams
    with its start time [ms] too, so it does not replay the first segment's
    noise; the biases are the run's (drawn from the seed alone)."""
    order = {"mocap_noise": 0, "gyro_noise": 1, "telemetry_noise": 2, "accel_noise": 3}
    t0 = root_context.get_time()
    later = () if t0 == 0.0 else (int(round(t0 * 1e3)),)
    for src, hold in sources:
        src.SetRandomContext(src.GetMyMutableContextFromRoot(root_context),
                             RandomGenerator(_seed(params.seed, order[src.get_name()], *later)))
        value = np.asarray(state, dtype=float) if hold.num_input_ports() and \
            hold.get_input_port().size() == 17 else np.asarray(
                specific_force if specific_force is not None else [0.0, 0.0, 9.81], dtype=float)
        hold.SetVectorState(hold.GetMyMutableContextFromRoot(root_context), value)
