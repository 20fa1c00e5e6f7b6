"""Parameters as dataclasses with units, loadable from YAML.

The vehicle defaults are the vehicle of Mueller & D'Andrea (ICRA 2014), which
reproduces the paper's printed equilibria (10)-(12) and gains (32), (34); see
``../shared/paper/VEHICLE.md`` and ``docs/conventions.md``.

Body frame B: x forward (towards rotor 1), y left (towards rotor 2), z up
along the thrust.  World frame W: z up, gravity along -z.
"""


import dataclasses as dc
import math
from typing import List

from pydrake.systems.analysis import GetIntegrationSchemes, SimulatorConfig

from .yamlio import check_number, check_numbers, is_number, short


@dc.dataclass
class VehicleParams:
    """Physical parameters of the quadrotor (SI units)."""

    # Mass [kg].  Source: Mueller & D'Andrea 2014 (VEHICLE.md).
    mass: float = 0.5
    # Arm length, centre of mass to rotor axis [m].  Source: VEHICLE.md.
    arm_length: float = 0.17
    # Body inertia about x and y [kg m^2].  Source: VEHICLE.md.
    Jxx: float = 3.2e-3
    Jyy: float = 3.2e-3
    # Body inertia about z [kg m^2].  Source: VEHICLE.md.
    Jzz: float = 5.5e-3
    # Rotor (propeller + motor) inertia about its axis [kg m^2].  Source: VEHICLE.md.
    Jr: float = 1.5e-5
    # Thrust coefficient k, f_i = k Omega_i^2 [N s^2].  Source: VEHICLE.md.
    k_thrust: float = 6.41e-6
    # Drag-torque coefficient d, tau_i = d Omega_i^2 [N m s^2].  Source: VEHICLE.md.
    d_drag: float = 1.08e-7
    # Yaw drag gamma, Jzz r_dot = ... - gamma r [N m s].  Source: VEHICLE.md.
    gamma_yaw: float = 2.75e-3
    # Gravity [m/s^2].
    gravity: float = 9.81
    # Translational drag b per world axis (x, y, z), acceleration -b * v [1/s].
    # Not given by the paper (eq. 5 names it only).  Chosen: 0.1 1/s, a light
    # linear drag (0.05 N at 1 m/s on this 0.5 kg vehicle).
    b_drag: List[float] = dc.field(default_factory=lambda: [0.1, 0.1, 0.1])
    # First-order motor time constant from commanded to actual rotor speed [s].
    # Not given by the paper.  Chosen: 0.015 s, typical of small brushless
    # motors with ~5 inch propellers.
    motor_time_constant: float = 0.015
    # Rotor-speed limit Omega_max [rad/s].  Not given by the paper.  Chosen:
    # 1000 rad/s, so that one rotor can still hover at 915 rad/s (eq. 12) but
    # has only 19 % thrust margin there (the paper's 3-rotor-loss conclusion:
    # hover only, no position control).
    max_rotor_speed: float = 1000.0
    # Rotor azimuths in B, measured from +x towards +y [deg]: rotor 1 on +x,
    # 2 on +y, 3 on -x, 4 on -y.  Convention of VEHICLE.md.
    rotor_azimuth_deg: List[float] = dc.field(default_factory=lambda: [0.0, 90.0, 180.0, 270.0])
    # Spin direction of each rotor along +z_B (+1 counter-clockwise seen from
    # above, -1 clockwise).  Rotors 1 and 3 clockwise, 2 and 4 counter-clockwise:
    # M_psi = d (O1^2 + O3^2 - O2^2 - O4^2) and the net rotor speed
    # Omega = -O1 + O2 - O3 + O4 of VEHICLE.md.
    rotor_spin: List[float] = dc.field(default_factory=lambda: [-1.0, 1.0, -1.0, 1.0])
    # Radius of the sphere that bounds the vehicle, for collision checks [m]:
    # arm plus propeller radius (0.17 + 0.08) rounded up.
    radius: float = 0.25
    # Gain of the quaternion-norm stabilisation term in the attitude
    # kinematics, q_dot += -c (|q|^2 - 1) q [1/s].  Numerical, not physical.
    quaternion_stabilization: float = 1.0

    def rotor_positions(self):
        """Rotor hub positions p_BRi in B as a list of (x, y) [m]."""
        exact = {0.0: (1.0, 0.0), 90.0: (0.0, 1.0), 180.0: (-1.0, 0.0), 270.0: (0.0, -1.0)}
        out = []
        for az in self.rotor_azimuth_deg:
            a = math.radians(az)
            c, s = exact.get(float(az) % 360.0, (math.cos(a), math.sin(a)))
            out.append((self.arm_length * c, self.arm_length * s))
        return out

    def hover_rotor_speed(self) -> float:
        """Rotor speed at which four healthy rotors hover [rad/s]."""
        return math.sqrt(self.mass * self.gravity / (4.0 * self.k_thrust))

    def validate(self) -> None:
        """Raise ValueError naming the first bad field (finite, in range; NaN fails)."""
        for name in ("mass", "arm_length", "Jxx", "Jyy", "Jzz", "k_thrust", "gravity",
                     "motor_time_constant", "max_rotor_speed", "radius"):
            check_number(f"vehicle.{name}", getattr(self, name), 0.0, lo_open=True)
        for name in ("Jr", "d_drag", "gamma_yaw", "quaternion_stabilization"):
            check_number(f"vehicle.{name}", getattr(self, name), 0.0)
        check_numbers("vehicle.b_drag", self.b_drag, 3, 0.0)
        check_numbers("vehicle.rotor_azimuth_deg", self.rotor_azimuth_deg, 4, -360.0, 360.0,
                      unit="deg")
        if len({round(float(a) % 360.0, 6) for a in self.rotor_azimuth_deg}) != 4:
            raise ValueError(f"vehicle.rotor_azimuth_deg = {short(self.rotor_azimuth_deg)}: "
                             "the four rotors need four different azimuths")
        if not (isinstance(self.rotor_spin, (list, tuple)) and len(self.rotor_spin) == 4
                and all(is_number(s) and s in (-1.0, 1.0) for s in self.rotor_spin)):
            raise ValueError(f"vehicle.rotor_spin = {short(self.rotor_spin)}: "
                             "must be 4 values of +1 or -1")
        hover = self.hover_rotor_speed()
        if not self.max_rotor_speed > hover:
            raise ValueError(f"vehicle.max_rotor_speed = {self.max_rotor_speed:g} rad/s: "
                             f"below the four-rotor hover speed {hover:.1f} rad/s of this "
                             "mass and k_thrust; the vehicle could not even hover")


@dc.dataclass
class SimulationParams:
    """How every closed-loop flight is integrated (simulate, missions, the
    planner's FLYs, campaigns)."""

    # Not in the keys of cached designs, calibrations and libraries: the
    # fused controller flies the separate systems' flights bit for bit.
    KEY_EXCLUDED = ("fused_controller",)

    # Drake's own integrator schema, applied with ApplySimulatorConfig.
    # Default: second-order Runge-Kutta at a fixed 2 ms step, one step per
    # sample of the 500 Hz controller: the measured error-versus-cost curve
    # of docs/control.md ("Integrator") puts it within 0.4 mm of a 1e-9
    # RK5 reference over 10 s, at two derivatives per step.  ``start_time``
    # must stay 0 (each flight sets its own start).
    simulator: SimulatorConfig = dc.field(default_factory=lambda: SimulatorConfig(
        integration_scheme="runge_kutta2", max_step_size=0.002, accuracy=1e-4,
        use_error_control=False))
    # Publish period of the closed loop's loggers [s]; 0: every integrator
    # step.  A multiple of the controller period keeps the integrator's
    # steps on the controller's sample instants.
    log_period: float = 0.01
    # Independent flights of one failure case from settled states (the FLY
    # library's calibration and library flights) are flown up to this many
    # at once in one diagram (planning/batched_flyer.py; they agree with flights
    # one by one to round-off, ~1e-13 m); 1: one by one [-].
    batch_size: int = 16
    # The plants' float derivative by the kernel that rotorloss_drake.codegen
    # generates from dynamics.plant_derivatives and numba compiles (the same
    # equations, round-off apart): 1.12x a single flight in process, 1.24x a
    # batch of 64 (benchmarks/bench_compiled_plant.py), but 0.5-0.9 s more per
    # command for numba's import and machine code (docs/control.md section 8,
    # "Session 24"); false: the Python path of dynamics.py.
    compiled_plant: bool = False
    # The sampled flight controller (position controller, the detected
    # case's attitude controller and mixer, the switch and the command's
    # zero-order hold) as one Drake system with one periodic update per
    # sample (control/fused_controller.py), calling the same law functions
    # on the same values: the same flight (tests/unit/test_fused_controller.py),
    # fewer Python crossings per sample (docs/control.md section 8,
    # "Session 29").  Needs controller.rate_hz > 0.
    fused_controller: bool = False
    # The fused controller's sample compiled by numba from the same functions
    # (control/compiled_chain.py; round-off apart); numba's compilation costs
    # seconds per process.  Needs fused_controller.
    compiled_controller: bool = False

    def validate(self):
        s = self.simulator
        schemes = GetIntegrationSchemes()
        if s.integration_scheme not in schemes:
            raise ValueError(f"simulation.simulator.integration_scheme = "
                             f"{short(s.integration_scheme)}: allowed {', '.join(schemes)}")
        check_number("simulation.simulator.max_step_size", s.max_step_size, 0.0, 10.0,
                     lo_open=True, unit="s")
        check_number("simulation.simulator.accuracy", s.accuracy, 0.0, 1.0, lo_open=True)
        check_number("simulation.simulator.target_realtime_rate", s.target_realtime_rate,
                     0.0, 1e6)
        if s.start_time != 0.0:
            raise ValueError(f"simulation.simulator.start_time = {short(s.start_time)}: must "
                             "be 0 (each flight sets its own start time)")
        check_number("simulation.log_period", self.log_period, 0.0, 1.0, unit="s")
        check_number("simulation.batch_size", self.batch_size, 1, 4096, integer=True)
        if not isinstance(self.compiled_plant, bool):
            raise ValueError(f"simulation.compiled_plant = {short(self.compiled_plant)}: "
                             "must be true or false")
        for name in ("fused_controller", "compiled_controller"):
            if not isinstance(getattr(self, name), bool):
                raise ValueError(f"simulation.{name} = {short(getattr(self, name))}: "
                                 "must be true or false")
        if self.compiled_controller and not self.fused_controller:
            raise ValueError("simulation.compiled_controller = true needs "
                             "simulation.fused_controller = true (it compiles the fused "
                             "controller's sample)")


@dc.dataclass
class ProfileParams:
    """The Fig. 2 input profile: hover speed plus one full sine period per interval.

    Interval i (i = 1..4) spans [(i-1) L, i L) with L = ``interval``; within it
    the excitation is ``a_i sin(2 pi tau / L)``, tau the time into the interval,
    so each rotor leaves and re-joins the hover speed smoothly and each moment
    (or thrust change) integrates to zero over its interval: the rate it builds
    up is taken out again and the angle settles.  The amplitudes are chosen as:

    - roll/pitch: a moment ``4 k l O_h a sin(.)`` (exact for +-a on a pair) ends
      the interval at ``4 k l O_h a L^2 / (2 pi J)`` = 20.4 deg for a = 15 rad/s
      -- the paper's "settling at around 20 deg".
    - yaw: ``8 d O_h a sin(.)`` (all four rotors); with a = 100 rad/s the yaw
      turns about 15 deg (less the yaw drag) while total thrust stays within
      5.3 % of hover (sum O_i^2 = 4 O_h^2 + 4 a^2 sin^2).
    - z: a = 50 rad/s changes the thrust by +24 % / -21 %; the vehicle climbs
      about 9 cm and ends interval 1 nearly at rest.
    """

    # Length of each of the four intervals [s].
    interval: float = 0.5
    # Interval 1: common change of all four rotor speeds [rad/s].
    z_amplitude: float = 50.0
    # Interval 2: +a on rotor 2, -a on rotor 4 (positive roll moment) [rad/s].
    roll_amplitude: float = 15.0
    # Interval 3: +a on rotor 3, -a on rotor 1 (positive pitch moment) [rad/s].
    pitch_amplitude: float = 15.0
    # Interval 4: +a on rotors 1 and 3, -a on 2 and 4 (positive yaw moment) [rad/s].
    yaw_amplitude: float = 100.0

    def duration(self) -> float:
        """Length of the whole profile, four intervals [s]."""
        return 4.0 * self.interval


@dc.dataclass
class OpenLoopSettings:
    """Simulation settings of the open-loop studies."""

    profile: ProfileParams = dc.field(default_factory=ProfileParams)
    # Length of the rotor-off runs (paper: 0.25 s) [s].
    rotor_off_duration: float = 0.25
    # Start position p_W, level and at rest [m].
    start_position: List[float] = dc.field(default_factory=lambda: [0.0, 0.0, 3.0])
    # Logging period of state and command in the profile case; the paper's step [s].
    log_period: float = 0.005
    # Logging period in the rotor-off cases [s]: finer, because near pitch
    # +-90 deg (gimbal lock) the Euler angles of a tumbling vehicle swing fast.
    rotor_off_log_period: float = 0.001
    # Target accuracy of Drake's error-controlled integrator (relative).
    # 1e-6 keeps the profile's states within 4e-7 of a 1e-10 run at 1/5 the
    # cost of 1e-8 (measured).
    integrator_accuracy: float = 1e-6
    # Largest integrator step [s]: the paper's step.
    max_step: float = 0.005

    def validate(self):
        """Raise ValueError naming the first bad field (NaN fails)."""
        pr = self.profile
        check_number("openloop.profile.interval", pr.interval, 0.0, 60.0, lo_open=True,
                     unit="s")
        for name in ("z_amplitude", "roll_amplitude", "pitch_amplitude", "yaw_amplitude"):
            check_number(f"openloop.profile.{name}", getattr(pr, name), -1e4, 1e4,
                         unit="rad/s")
        for name, hi in (("rotor_off_duration", 60.0), ("log_period", 1.0),
                         ("rotor_off_log_period", 1.0), ("max_step", 1.0)):
            check_number(f"openloop.{name}", getattr(self, name), 0.0, hi, lo_open=True,
                         unit="s")
        check_number("openloop.integrator_accuracy", self.integrator_accuracy, 0.0, 1.0,
                     lo_open=True)
        check_numbers("openloop.start_position", self.start_position, 3, -1e3, 1e3, unit="m")
