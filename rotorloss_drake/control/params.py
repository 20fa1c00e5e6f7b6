"""Controller parameters (dataclasses with units), loadable from YAML."""

import dataclasses as dc
from typing import List

from ..yamlio import check_number, check_numbers, short


@dc.dataclass
class LqrWeights:
    """Diagonal LQR weights on the reduced state and the reduced inputs."""

    # Diagonal of Q over the reduced state (n_x, n_y [-], p, q, r [rad/s]...).
    Q: List[float] = dc.field(default_factory=list)
    # Diagonal of R over the reduced inputs [1/N^2].
    R: List[float] = dc.field(default_factory=list)
    # Diagonal of Q on the integrals of the first reduced states (n_x, or
    # n_x and n_y) [1/s^2]; empty = no integral action.
    Q_integral: List[float] = dc.field(default_factory=list)


def _one():  # paper section VI.C, 1 rotor loss: 20 on attitude, 1 s^2 on rates, R = 1
    return LqrWeights(Q=[20.0, 20.0, 1.0, 1.0, 1.0], R=[1.0, 1.0])


def _two():
    # The paper's stated Q = diag(100, 100, 0, 0), R = 0.75.  They do not give
    # the printed K(2) (VEHICLE.md item 1), but on our consistent
    # linearisation they damp better than a rate-weighted Q = diag(100, 100,
    # 1, 1) (closed-loop damping ratio 0.27 against 0.09; docs/control.md).
    # Integral action, as the paper adds: on the n_x error only - one input
    # cannot integrate both (n_y has a transmission zero at s = 0, the
    # augmented pair is not stabilisable).  Measured effect is small: the
    # steady-state position error is below 1 mm with or without it.
    return LqrWeights(Q=[100.0, 100.0, 0.0, 0.0], R=[0.75], Q_integral=[20.0])


def _spinup():
    # Two opposing lost, along the level spin-up (r < r_bar); see design.py.
    # Light rate weights and a costlier input keep the low-r gains (where
    # roll is reached only through the rotor gyroscope) from over-tilting:
    # a smaller swing after a rotor loss at hover than (100, 100, 1, 1) /
    # 0.75 (measured in docs/control.md).
    return LqrWeights(Q=[100.0, 100.0, 0.2, 0.2], R=[5.0])


def _two_adjacent():
    # Two adjacent lost (the paper's future work; docs/control.md): one
    # input, u = f_a - f_b of the two remaining rotors, on (n_x, n_y, p, q)
    # about the relaxed hover of minimum |w| (lambda 0.515), as three rotors.
    return LqrWeights(Q=[100.0, 100.0, 1.0, 1.0], R=[4.0])


def _three():  # paper: 100 on attitude, 1 s^2 on rates, R = 4
    return LqrWeights(Q=[100.0, 100.0, 1.0, 1.0], R=[4.0])


def _nominal():
    # Four healthy rotors: (n_x, n_y, yaw, p, q, r), inputs (roll, pitch, yaw) [N].
    # 1000 on the reduced attitude: during the detection delay a stiffer
    # four-rotor loop lets a lost rotor tip the vehicle less, which shrinks
    # the transition swing (docs/planning.md, "The transition envelope";
    # 100 was flown before).  The attitude poles move to about 41 rad/s,
    # below the 67 rad/s motors: the loop stays stable with the motor time
    # constant doubled, not tripled (3000 would not survive a doubling).
    return LqrWeights(Q=[1000.0, 1000.0, 4.0, 1.0, 1.0, 0.5], R=[1.0, 1.0, 1.0])


@dc.dataclass
class PositionGains:
    """PD position loop (35): a_des = -kp d - kd d_dot, per axis group."""

    # Horizontal (x, y) proportional gain [1/s^2].
    kp_xy: float = 1.5
    # Horizontal derivative gain [1/s].
    kd_xy: float = 2.2
    # Vertical proportional gain [1/s^2].
    kp_z: float = 4.0
    # Vertical derivative gain [1/s].
    kd_z: float = 4.0
    # Largest horizontal acceleration the loop may ask for [m/s^2].
    max_accel_xy: float = 3.0
    # Largest vertical acceleration the loop may ask for (up or down) [m/s^2].
    max_accel_z: float = 3.0
    # Position error is clipped to this length before the PD [m] ("carrot").
    max_position_error: float = 1.5
    # Smallest thrust margin over hover, (T_max n_z - m g) / (m g), for which
    # position control is attempted [-]; below it, hover/attitude (and
    # descent) only.  0.25: the PD asks for up to ~0.3 g and the attitude
    # feedback on the same rotors needs headroom of its own.
    min_thrust_margin: float = 0.25
    # Largest horizontal speed the four-rotor loop asks for [m/s] (inf: no
    # limit; the PD is then a = kp e - kd v).  Momentum at the loss adds to
    # the transition swing (measured in docs/planning.md, "The transition
    # envelope"), so healthy cruise is slow.  The damaged cases are not
    # limited: they are planned on their own flights.
    cruise_speed: float = 0.4
    # Descent speed of a hover-and-land [m/s].
    land_speed: float = 0.5
    # Largest horizontal acceleration of a hover-and-land's guidance toward
    # its landing spot [m/s^2] (a tilt of ~3 deg at 0.5); 0: no horizontal
    # control.  Small enough for the one-rotor vehicle's 0.19 thrust margin.
    land_accel_xy: float = 0.5
    # Time constant of the low-pass filter on the measured position and
    # velocity [s]: passes the 1-2 rad/s position loop, attenuates the
    # 16-36 rad/s precession of a spinning vehicle.
    velocity_filter_time_constant: float = 0.1
    # Integral action on the horizontal position error [1/s^3] (0: the
    # paper's PD, eq. 35).  s^3 + kd s^2 + kp s + ki: poles -1, -0.84,
    # -0.36 with the default gains (stable for ki < kp kd).
    ki_xy: float = 0.3
    # Integral action on the altitude error [1/s^3] (0: the paper's PD):
    # poles -2.74, -0.63 +- 0.39j with the default gains (ki < kp kd).
    # It removes the standing offset of a heavier or weaker vehicle than
    # designed (+10 % mass: 0.245 m with the PD alone).
    ki_z: float = 1.5
    # Anti-windup (conditional integration): an axis group integrates only
    # while its position error is within its radius [m], the active case
    # holds position (not hover-and-land), its acceleration demand is not
    # clipped and no rotor of the active mixer saturates.  Horizontal: near
    # the set-point only, so that a waypoint approach does not wind it up.
    # Vertical: up to the carrot (a +25 % mass sags 0.61 m with the PD).
    integral_radius_xy: float = 0.5
    integral_radius_z: float = 1.5
    # ... and not while its error closes at this speed or faster [m/s]: a
    # standing offset (or a sag), not a transient (inf: no speed gate).  A
    # perturbed four-rotor start (tests/closed_loop/test_convergence.py)
    # overshoots 0.094 m in z and is 0.076 m off after 6 s without the gate,
    # 0.033 m and 0.023 m with it.
    integral_speed: float = 0.15
    # The integral's contribution is clamped to these accelerations [m/s^2]
    # (xy: length of the horizontal part; z: up or down).  2.5 m/s^2 covers
    # a vehicle 25 % heavier than designed.
    max_integral_accel_xy: float = 1.0
    max_integral_accel_z: float = 2.5
    # Jerk limit of the four-rotor loop's horizontal demand [m/s^3] (0: none;
    # only with the sampled controller, rate_hz > 0): a slew limit on the
    # demanded acceleration, so that the vehicle never pitches fast into a
    # manoeuvre a rotor loss could not be caught from (docs/reliability.md:
    # without it, losses in the first 0.075 s of a hard brake flipped the
    # vehicle).  8: a 3 m/s^2 demand is reached in 0.375 s.  The damaged
    # cases are not limited.
    max_jerk_xy: float = 8.0

    @property
    def has_integral(self) -> bool:
        return self.ki_xy > 0 or self.ki_z > 0


@dc.dataclass
class TransitionParams:
    """How a single-rotor loss is entered from level, non-spinning flight.

    Switched on alone at the failure, the lambda = 0.82 LQR (designed about a
    26 deg tilted attitude spinning at 18.6 rad/s) swings the vehicle ~8 m
    sideways.  Instead: (1) spin-up: fly the design of "the opposite rotor
    lost too" (its rotor commanded to 0), whose relaxed hover is level
    (n = e3, 30 rad/s): the yaw spins up with the thrust vertical and the
    position loop engaged; (2) at ``hold_time`` switch to the one-lost design
    at ``lambda_start`` (a nearly level member of the family, close to the
    spun-up state) and ramp lambda to its final value over ``ramp_time``,
    with equilibrium and gains scheduled on lambda.
    """

    # Lambda of the first one-lost member flown after the spin-up [-].
    lambda_start: float = 0.3
    # Duration of the spin-up on the opposite pair, from the switch [s].
    hold_time: float = 4.0
    # Duration of the linear ramp from lambda_start to the final lambda [s].
    ramp_time: float = 3.0
    # Number of lambda samples of the gain schedule [-].
    samples: int = 8


@dc.dataclass
class FdiParams:
    """Failure detection and isolation from measured signals, and the
    effectiveness threshold h* (see :mod:`rotorloss_drake.control.fdi`).

    Thresholds come from the sensor noise (``sensors:``): the detector
    computes the standard deviation of its effectiveness estimate at hover
    from the configured gyro and accelerometer noise, and declares a rotor
    faulty when its estimate stays below ``1 - (z sigma + model_allowance)``
    for ``persistence_time``, with z set by ``false_alarm_rate_per_hour``.
    """

    # Forgetting time constant of the least-squares effectiveness estimate [s].
    window_time_constant: float = 0.04
    # Design false-alarm rate per rotor-set decision [1/h]; sets z.
    false_alarm_rate_per_hour: float = 0.01
    # Effectiveness error the model may make without a fault [-].  Uniform
    # errors cancel in the normalisation, but an inertia error scales the
    # moment rows and a thrust-coefficient error the thrust row, unlike each
    # other: with +-10 % inertia and +-5 % thrust coefficient the estimate
    # of a healthy rotor was seen down to 0.8 for 0.15 s in a hard brake
    # (docs/control.md section 11).  A weaker loss than this is not told.
    model_allowance: float = 0.3
    # A rotor is declared lost after its estimate has stayed below h* (or
    # its speed residual above the allowance) for this long [s] ...
    persistence_time: float = 0.01
    # ... and weak (flown, allocated with its estimate) after it has stayed
    # below the threshold for this long [s]: a partial loss can wait, and a
    # loss's transient (the estimate of its neighbours dips while the least
    # squares sorts out which rotor it was) must not read as one.
    partial_persistence_time: float = 0.1
    # A sample whose residual against the current estimate has chi^2 (4
    # rows, each over its noise variance) above this restarts the least
    # squares on the new data [-] (P(chi^2_4 > 100) ~ 1e-20 without a fault).
    reset_chi2: float = 100.0
    # Speed-telemetry residual allowed without a fault, as a fraction of
    # max_rotor_speed [-] (used when sensors.telemetry is on).
    speed_allowance: float = 0.05
    # h* = (1 + effectiveness_margin) f_hover / f_max: below it a weak rotor
    # cannot carry its hover share with this much thrust headroom left for
    # attitude control, and the vehicle switches to the case with that
    # rotor lost (the rotor is stopped) [-].
    effectiveness_margin: float = 0.5

    def validate(self):
        check_number("controller.fdi.window_time_constant", self.window_time_constant, 0.0,
                     10.0, lo_open=True, unit="s")
        check_number("controller.fdi.false_alarm_rate_per_hour", self.false_alarm_rate_per_hour,
                     0.0, 1e6, lo_open=True, unit="1/h")
        check_number("controller.fdi.model_allowance", self.model_allowance, 0.0, 0.9)
        check_number("controller.fdi.persistence_time", self.persistence_time, 0.0, 10.0,
                     unit="s")
        check_number("controller.fdi.partial_persistence_time", self.partial_persistence_time,
                     0.0, 10.0, unit="s")
        check_number("controller.fdi.reset_chi2", self.reset_chi2, 0.0, 1e12, lo_open=True)
        check_number("controller.fdi.speed_allowance", self.speed_allowance, 0.0, 1.0)
        check_number("controller.fdi.effectiveness_margin", self.effectiveness_margin, 0.0,
                     10.0)


@dc.dataclass
class ControllerParams:
    """Every controller setting."""

    # Linearisation to design on: "consistent" (n_z eliminated, B through our
    # mixer) or "paper" (the paper's construction, for reproduction only).
    linearization: str = "consistent"
    # Final lambda of the one-lost case; 0 = the lambda of minimum |w| (0.82).
    lambda_one: float = 0.0
    one: LqrWeights = dc.field(default_factory=_one)
    two_opposing: LqrWeights = dc.field(default_factory=_two)
    three: LqrWeights = dc.field(default_factory=_three)
    two_adjacent: LqrWeights = dc.field(default_factory=_two_adjacent)
    spinup: LqrWeights = dc.field(default_factory=_spinup)
    nominal: LqrWeights = dc.field(default_factory=_nominal)
    position: PositionGains = dc.field(default_factory=PositionGains)
    transition: TransitionParams = dc.field(default_factory=TransitionParams)
    # Delay between a rotor failing and the supervisor switching [s] (the
    # paper asks for 0.1-0.15 s), with the oracle detector.
    detection_delay: float = 0.1
    # Failure detection: "oracle" (the true health, detection_delay later:
    # the paper's assumption) or "residual" (decided from the measured
    # gyro, accelerometer and, if on, rotor-speed telemetry: control/fdi.py).
    detector: str = "oracle"
    fdi: FdiParams = dc.field(default_factory=FdiParams)
    # Desired yaw of the nominal controller [rad].
    yaw_desired: float = 0.0
    # LQR horizon [s]: 0 = infinite-horizon LQR (flown); > 0 = the
    # finite-horizon form (28)-(31) through Drake's
    # FiniteHorizonLinearQuadraticRegulator, its gain at t = 0.
    lqr_horizon: float = 0.0
    # Update rate of the flight controller [Hz]: the position loop, attitude
    # controllers, mixers, switch, detector and waypoint follower are
    # evaluated at this rate and their rotor-speed command held between
    # updates (zero-order hold), as on a vehicle's flight computer.  0: the
    # continuous-time form (every integrator stage; docs/control.md
    # compares the two).
    rate_hz: float = 500.0
    # LQR synthesis: "continuous" (LinearQuadraticRegulator on the
    # continuous linearisation, flown sampled or not) or "discrete"
    # (DiscreteTimeLinearQuadraticRegulator on its zero-order-hold
    # discretisation at rate_hz, Q and R scaled by the period; needs
    # rate_hz > 0).  docs/control.md compares them at 500 and 100 Hz.
    lqr_form: str = "continuous"

    @property
    def period(self) -> float:
        """The controller's sample period [s] (0 = continuous)."""
        return 1.0 / self.rate_hz if self.rate_hz > 0 else 0.0

    def validate(self):
        """Raise ValueError naming the first bad field (finite, in range; NaN fails)."""
        if self.linearization not in ("consistent", "paper"):
            raise ValueError(f"controller.linearization = {short(self.linearization)}: "
                             "allowed 'consistent' or 'paper'")
        check_number("controller.lambda_one", self.lambda_one, 0.0, 100.0)
        check_number("controller.detection_delay", self.detection_delay, 0.0, 10.0, unit="s")
        if self.detector not in ("oracle", "residual"):
            raise ValueError(f"controller.detector = {short(self.detector)}: allowed 'oracle' "
                             "or 'residual'")
        self.fdi.validate()
        check_number("controller.yaw_desired", self.yaw_desired, -100.0, 100.0, unit="rad")
        check_number("controller.lqr_horizon", self.lqr_horizon, 0.0, 600.0, unit="s")
        check_number("controller.rate_hz", self.rate_hz, 0.0, 1.0e5, unit="Hz")
        if self.lqr_form not in ("continuous", "discrete"):
            raise ValueError(f"controller.lqr_form = {short(self.lqr_form)}: allowed "
                             "'continuous' or 'discrete'")
        if self.lqr_form == "discrete" and not self.rate_hz > 0:
            raise ValueError("controller.lqr_form = 'discrete' needs controller.rate_hz > 0 "
                             "(the period it discretises at)")
        if self.lqr_form == "discrete" and self.lqr_horizon > 0:
            raise ValueError("controller.lqr_form = 'discrete' is infinite-horizon only: "
                             "set controller.lqr_horizon to 0")
        if 0 < self.rate_hz < 10:
            raise ValueError(f"controller.rate_hz = {self.rate_hz:g} Hz: allowed 0 "
                             "(continuous) or >= 10 Hz (docs/control.md: with the "
                             "continuous LQR gains the four-rotor loop needs >= 100 Hz)")
        # Sizes of the reduced state and input of each case (failure_cases.py,
        # controllability.py): (Q entries, R entries).
        for name, (n, m) in (("one", (5, 2)), ("two_opposing", (4, 1)), ("three", (4, 1)),
                             ("two_adjacent", (4, 1)), ("spinup", (4, 1)),
                             ("nominal", (6, 3))):
            w = getattr(self, name)
            check_numbers(f"controller.{name}.Q", w.Q, n, 0.0)
            check_numbers(f"controller.{name}.R", w.R, m, 0.0, lo_open=True)
            check_numbers(f"controller.{name}.Q_integral", w.Q_integral, None, 0.0)
            if len(w.Q_integral) > min(2, m):
                raise ValueError(f"controller.{name}.Q_integral = {short(w.Q_integral)}: at "
                                 f"most {min(2, m)} entries (one per integrated attitude "
                                 "error the inputs can zero)")
        p = self.position
        for name in ("kp_xy", "kd_xy", "kp_z", "kd_z", "max_accel_xy", "max_accel_z",
                     "max_position_error", "land_speed", "velocity_filter_time_constant"):
            check_number(f"controller.position.{name}", getattr(p, name), 0.0, lo_open=True)
        for name in ("min_thrust_margin", "land_accel_xy", "ki_xy", "ki_z", "integral_radius_xy",
                     "integral_radius_z", "integral_speed",
                     "max_integral_accel_xy", "max_integral_accel_z", "max_jerk_xy"):
            check_number(f"controller.position.{name}", getattr(p, name), 0.0)
        for name, kp, kd in (("ki_xy", p.kp_xy, p.kd_xy), ("ki_z", p.kp_z, p.kd_z)):
            if getattr(p, name) >= kp * kd:
                axes = name[3:]
                raise ValueError(f"controller.position.{name} = {getattr(p, name):g} 1/s^3: "
                                 f"must be < kp_{axes} * kd_{axes} = {kp * kd:g} (above it the "
                                 "loop s^3 + kd s^2 + kp s + ki is unstable)")
        check_number("controller.position.cruise_speed", p.cruise_speed, 0.0, lo_open=True,
                     allow_inf=True, unit="m/s")
        t = self.transition
        check_number("controller.transition.lambda_start", t.lambda_start, 0.0, 100.0,
                     lo_open=True)
        check_number("controller.transition.hold_time", t.hold_time, 0.0, 600.0, unit="s")
        check_number("controller.transition.ramp_time", t.ramp_time, 0.0, 600.0, unit="s")
        check_number("controller.transition.samples", t.samples, 2, 100, integer=True)
