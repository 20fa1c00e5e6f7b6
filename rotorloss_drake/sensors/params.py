"""Sensor noise and rates (SI units), loadable from YAML under ``sensors:``."""

import dataclasses as dc

from ..yamlio import check_number


@dc.dataclass
class SensorParams:
    """What the flight controller measures, and how well.

    Off by default (``enabled: false``): the controllers read the true
    state, the noiseless path that reproduces the paper.  On, they read the
    ``measured_state`` of :class:`~rotorloss_drake.sensors.MeasuredState`:
    motion-capture pose and velocity, gyro rates, and rotor-speed telemetry,
    each sampled at its own rate and noisy.  Defaults (sources):

    - gyro: a Bosch BMI088-class MEMS IMU, rate noise density 0.014 deg/s
      per sqrt(Hz) over a 230 Hz bandwidth -> 0.0037 rad/s per sample,
      read at the controller's 500 Hz (a faster IMU's extra samples would
      not be read, and would split the integrator's steps); a residual
      bias after calibration of 0.3 deg/s (0.005 rad/s) per axis, drawn
      once per run;
    - accelerometer: the same IMU's, noise density 175 ug per sqrt(Hz)
      over 230 Hz -> 0.026 m/s^2 per sample at 500 Hz; a residual bias of
      5 mg (0.05 m/s^2) per axis after calibration, drawn once per run;
    - motion capture (Vicon/OptiTrack class) at 100 Hz: 0.5 mm position,
      0.002 rad (0.1 deg) attitude, and 0.01 m/s velocity noise (its
      filtered difference);
    - ESC rotor-speed telemetry at 500 Hz: 5 rad/s (``telemetry: false``:
      no telemetry; the rotor speeds of ``measured_state`` are then 0).
    """

    # Fields left out of cache keys (see ``flight_seed``).
    KEY_EXCLUDED = ("flight_seed",)

    # Fly on the measurements (True) or on the true state (False).
    enabled: bool = False
    # Seed of the noise sources and the gyro bias [-].
    seed: int = 0
    # Seed of the noise of a mission's own flights when it differs from
    # ``seed``, which the planner's flights (FLYs, swing libraries, the route
    # flown once) keep; -1: ``seed``.  A campaign's mission case sets it to
    # its own draw (campaign/cases.py), so the planner's cached flights are
    # shared by the cases.  Not part of any cache key
    # (:func:`rotorloss_drake.config.dataclass_key`); read by
    # :func:`rotorloss_drake.config.flown_config` alone.
    flight_seed: int = -1
    # Gyro sample rate [Hz], white noise per sample [rad/s], bias std [rad/s].
    imu_rate_hz: float = 500.0
    gyro_noise_std: float = 0.0037
    gyro_bias_std: float = 0.005
    # Accelerometer (same IMU, same rate): white noise per sample and bias
    # std of the specific force [m/s^2].
    accel_noise_std: float = 0.026
    accel_bias_std: float = 0.05
    # Motion-capture rate [Hz]; position [m], velocity [m/s] and attitude
    # [rad] (a small rotation about a random axis) noise per sample.
    mocap_rate_hz: float = 100.0
    position_noise_std: float = 0.0005
    velocity_noise_std: float = 0.01
    attitude_noise_std: float = 0.002
    # The controllers read the attitude of a complementary filter on the
    # gyro and the motion capture (sensors/attitude_filter.py) instead of
    # the motion-capture attitude held between its samples; its gains: the
    # share of the attitude error corrected per motion-capture sample [-]
    # and the bias correction per radian of error [rad/s / rad].
    attitude_filter: bool = False
    attitude_filter_gain: float = 0.1
    attitude_filter_bias_gain: float = 0.25
    # Rotor-speed telemetry (ESC feedback) on or off, its rate [Hz] and
    # noise per sample [rad/s].
    telemetry: bool = True
    telemetry_rate_hz: float = 500.0
    rotor_speed_noise_std: float = 5.0

    def validate(self) -> None:
        """Raise ValueError naming the first bad field (finite, in range; NaN fails)."""
        check_number("sensors.seed", self.seed, 0, 2 ** 32 - 1, integer=True)
        check_number("sensors.flight_seed", self.flight_seed, -1, 2 ** 32 - 1, integer=True)
        for name in ("imu_rate_hz", "mocap_rate_hz", "telemetry_rate_hz"):
            check_number(f"sensors.{name}", getattr(self, name), 0.0, 1e5, lo_open=True,
                         unit="Hz")
        for name in ("telemetry", "attitude_filter"):
            if not isinstance(getattr(self, name), bool):
                raise ValueError(f"sensors.{name} = {getattr(self, name)!r}: allowed true or "
                                 "false")
        check_number("sensors.attitude_filter_gain", self.attitude_filter_gain, 0.0, 1.0,
                     lo_open=True)
        check_number("sensors.attitude_filter_bias_gain", self.attitude_filter_bias_gain, 0.0,
                     100.0)
        if not isinstance(self.telemetry, bool):
            raise ValueError(f"sensors.telemetry = {self.telemetry!r}: allowed true or false")
        for name, unit in (("gyro_noise_std", "rad/s"), ("gyro_bias_std", "rad/s"),
                           ("accel_noise_std", "m/s^2"), ("accel_bias_std", "m/s^2"),
                           ("position_noise_std", "m"), ("velocity_noise_std", "m/s"),
                           ("attitude_noise_std", "rad"), ("rotor_speed_noise_std", "rad/s")):
            check_number(f"sensors.{name}", getattr(self, name), 0.0, 1e3, unit=unit)
