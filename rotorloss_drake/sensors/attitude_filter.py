"""A complementary attitude filter on the gyro and the motion-capture attitude.

The motion-capture attitude arrives at 100 Hz, while a vehicle that lost a
rotor spins at 16-36 rad/s: held for 10 ms, it lags by up to 0.36 rad of
yaw.  The filter propagates the attitude with the bias-corrected gyro at
the IMU rate and pulls it toward each new motion-capture sample, estimating
the gyro bias (Mahony's explicit complementary filter, in discrete time):

- every IMU sample: ``q <- q (x) exp((w_gyro - b) dt / 2)``;
- at a new motion-capture sample, with ``e`` the small rotation from ``q``
  to the measured attitude (body frame, rad): ``q <- q (x) exp(k_q e / 2)``
  and ``b <- b - k_b e``.

The controllers then read its ``filtered_state``: the motion-capture
position and velocity, the filtered attitude and the gyro less the bias
estimate.  Everything a sampled-data update reads is one IMU period old
(Drake evaluates simultaneous updates on the state before them), so the
output is the estimate propagated one period ahead.
"""

import math

import numpy as np
from pydrake.systems.framework import EventStatus, LeafSystem


def _qmul(a, b):
    aw, ax, ay, az = a
    bw, bx, by, bz = b
    return [aw * bw - ax * bx - ay * by - az * bz, aw * bx + ax * bw + ay * bz - az * by,
            aw * by - ax * bz + ay * bw + az * bx, aw * bz + ax * by - ay * bx + az * bw]


def _qexp(v):
    """The unit quaternion of the rotation vector ``v`` [rad]."""
    th = math.sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2])
    s = math.sin(th / 2) / th if th > 1e-12 else 0.5
    return [math.cos(th / 2), s * v[0], s * v[1], s * v[2]]


def _normalised(q):
    n = math.sqrt(sum(c * c for c in q))
    return [c / n for c in q]


class AttitudeFilter(LeafSystem):
    """Gyro-propagated attitude corrected by motion capture (module docstring).

    .. pydrake_system::

        name: AttitudeFilter
        input_ports:
        - measured_state
        output_ports:
        - filtered_state

    ``measured_state`` (17): MeasuredState's output (motion capture, gyro,
    telemetry).  ``filtered_state`` (17): the same layout with q_WB from the
    filter and w_B less the estimated bias.  Discrete state: q (4), the
    gyro bias estimate b (3) [rad/s], the last motion-capture attitude (4),
    the number of updates so far (the first, at the start, only reads).
    """

    def __init__(self, period: float, attitude_gain: float, bias_gain: float,
                 mocap_period: float):
        super().__init__()
        if not period > 0:
            raise ValueError(f"attitude filter period {period!r} s: must be > 0")
        self.period, self.k_q, self.k_b = float(period), float(attitude_gain), float(bias_gain)
        # A new motion-capture sample is read every this many updates: by
        # the clock, not by a change of value (the noise sources are
        # unrestricted updates, applied before this one at the same instant,
        # so the value also changes at the sampling instant itself, with the
        # sample before).
        self._every = max(1, int(round(mocap_period / self.period)))
        self._in = self.DeclareVectorInputPort("measured_state", 17)
        z = np.zeros(12)  # q, b, last motion-capture attitude, updates so far
        z[0] = z[7] = 1.0
        self._z = self.DeclareDiscreteState(z)
        self.DeclareVectorOutputPort("filtered_state", 17, self._calc,
                                     prerequisites_of_calc={self.xd_ticket(),
                                                            self._in.ticket()})
        self.DeclarePeriodicDiscreteUpdateEvent(self.period, 0.0, self._update)

    def reset(self, context, quaternion, bias=(0.0, 0.0, 0.0)):
        """Start at ``quaternion`` (w, x, y, z) with the bias estimate ``bias``."""
        q = _normalised([float(c) for c in quaternion])
        context.SetDiscreteState(self._z, np.array(q + [float(b) for b in bias] + q + [0.0]))

    def _update(self, context, ds):
        x = self._in.Eval(context).tolist()
        z = context.get_discrete_state(self._z).get_value().tolist()
        q, b = z[0:4], z[4:7]  # z[7:11]: the last measured quaternion
        qm = x[6:10]
        n = int(z[11])
        if n == 0:  # the start: the inputs are the initial state, q is its estimate
            ds.set_value(self._z, np.array(q + b + list(qm) + [1.0]))
            return EventStatus.Succeeded()
        if (n - 1) % self._every == 0:  # a new motion-capture sample: correct
            qi = [q[0], -q[1], -q[2], -q[3]]
            d = _qmul(qi, _normalised(qm))
            if d[0] < 0:
                d = [-c for c in d]
            e = [2.0 * d[1], 2.0 * d[2], 2.0 * d[3]]
            q = _qmul(q, _qexp([self.k_q * c for c in e]))
            b = [b[i] - self.k_b * e[i] for i in range(3)]
        w = [x[10 + i] - b[i] for i in range(3)]
        q = _normalised(_qmul(q, _qexp([c * self.period for c in w])))
        ds.set_value(self._z, np.array(q + b + list(qm) + [n + 1.0]))
        return EventStatus.Succeeded()

    def _calc(self, context, output):
        x = self._in.Eval(context).tolist()
        z = context.get_discrete_state(self._z).get_value().tolist()
        q, b = z[0:4], z[4:7]
        w = [x[10 + i] - b[i] for i in range(3)]
        # The estimate is for the sample read at the last update; one
        # period ahead with the gyro it read.
        qa = _qmul(q, _qexp([c * self.period for c in w]))
        output.SetFromVector(np.array(x[0:6] + qa + w + x[13:17]))
