"""Open-loop studies of the paper's section V.B (Figs. 2-8), simulated in Drake.

Two kinds of case, both started level and at rest at ``start_position``:

- ``profile`` (Figs. 2-4): four rotors healthy, driven for 2 s by the input
  profile of Fig. 2 (:func:`profile_speeds`): four intervals exciting z, roll,
  pitch and yaw in turn.
- ``rotor4``, ``rotors24``, ``rotors34``, ``rotors234`` (Figs. 5-8): the named
  rotors are lost at t = 0 (a :class:`~rotorloss_drake.failure.FailureSchedule`
  sets their health to 0), the others are commanded at the four-rotor hover
  speed, for 0.25 s.

Body-frame moment convention (VEHICLE.md, ``dynamics.rotor_wrench``):
roll M_phi = k l (O2^2 - O4^2), pitch M_theta = k l (O3^2 - O1^2),
yaw M_psi = d (O1^2 + O3^2 - O2^2 - O4^2).  World frame W is z up.

No plotting here: see :mod:`rotorloss_drake.plotting.openloop_figures`.

About 350 lines: the Fig. 2 profile, the rotor-off cases and the
equilibrium open loop (Figs. 12-13) share one diagram builder here.
"""


import dataclasses as dc
import math

import numpy as np
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import BasicVector, DiagramBuilder, LeafSystem
from pydrake.systems.primitives import VectorLogSink

from . import dynamics
from .failure import FailureSchedule, RotorFailure
from .params import OpenLoopSettings, ProfileParams, VehicleParams
from .plant import RotorLossQuadrotor

# Case name -> rotors (numbers 1-4) lost at t = 0.
CASES: dict[str, tuple[int, ...]] = {
    "profile": (),
    "rotor4": (4,),
    "rotors24": (2, 4),
    "rotors34": (3, 4),
    "rotors234": (2, 3, 4),
}


def profile_speeds(t: float, hover_speed: float, params: ProfileParams) -> np.ndarray:
    """Commanded rotor speeds O_1..O_4 [rad/s] of the Fig. 2 profile at time t [s].

    Hover speed ``hover_speed`` [rad/s] outside [0, 4 L) and between excitations.
    """
    cmd = np.full(4, float(hover_speed))
    L = params.interval
    if t < 0.0 or t >= 4.0 * L:
        return cmd
    k = int(t // L)
    s = math.sin(2.0 * math.pi * (t - k * L) / L)
    if k == 0:  # z: all rotors up, down, back to hover
        cmd += params.z_amplitude * s
    elif k == 1:  # roll: k l (O2^2 - O4^2)
        cmd[1] += params.roll_amplitude * s
        cmd[3] -= params.roll_amplitude * s
    elif k == 2:  # pitch: k l (O3^2 - O1^2)
        cmd[2] += params.pitch_amplitude * s
        cmd[0] -= params.pitch_amplitude * s
    else:  # yaw: d (O1^2 + O3^2 - O2^2 - O4^2)
        cmd[[0, 2]] += params.yaw_amplitude * s
        cmd[[1, 3]] -= params.yaw_amplitude * s
    return cmd


class RotorSpeedProfile(LeafSystem):
    """Open-loop rotor-speed command: the Fig. 2 profile, zero on lost rotors.

    .. pydrake_system::

        name: RotorSpeedProfile
        output_ports:
        - rotor_speed_command

    - ``rotor_speed_command`` (4) [rad/s]: :func:`profile_speeds` at the
      context time, with the entries of ``lost_rotors`` (numbers 1-4) set to 0.
      A rotor-off case uses ``ProfileParams`` with zero amplitudes: constant
      hover speed on the remaining rotors.

    Why a LeafSystem and not ``TrajectorySource``: the profile is closed form,
    so evaluating it exactly avoids interpolation knots that the integrator
    would have to land on, and the output port gets a name
    (``TrajectorySource``'s is the anonymous ``y0``).  Its cost, one Python
    call per derivative evaluation, is negligible for these 2 s runs.
    """

    def __init__(self, hover_speed: float, params: ProfileParams,
                 lost_rotors: tuple[int, ...] = ()):
        super().__init__()
        self.hover_speed = float(hover_speed)  # [rad/s]
        self.params = params
        self._mask = np.array([0.0 if i + 1 in lost_rotors else 1.0 for i in range(4)])
        self._out = self.DeclareVectorOutputPort(
            "rotor_speed_command", 4, self._calc,
            prerequisites_of_calc={self.time_ticket()})

    def get_rotor_speed_command_output_port(self):
        return self._out

    def command_at(self, t: float) -> np.ndarray:
        """The command [rad/s] at time t [s] (pure; same as the output port)."""
        return profile_speeds(t, self.hover_speed, self.params) * self._mask

    def _calc(self, context, output: BasicVector):
        output.SetFromVector(self.command_at(context.get_time()))


@dc.dataclass
class OpenLoopResult:
    """Logged trajectory of one open-loop case, sampled every log period."""

    case: str
    # Rotors (1-4) lost at t = 0.
    lost_rotors: tuple[int, ...]
    # Sample times (N,) [s].
    times: np.ndarray
    # Plant states (N, 17): p_W [m], v_W [m/s], q_WB (wxyz), w_B [rad/s], O_i [rad/s].
    states: np.ndarray
    # Commanded rotor speeds (N, 4) [rad/s].
    commands: np.ndarray
    # Roll, pitch, yaw (N, 3) [rad], Z-Y-X, unwrapped in time; for plots only.
    euler: np.ndarray
    # Start times of the profile's excitation intervals [s] (empty if rotor-off).
    interval_starts: tuple[float, ...] = ()


def check_case(case: str) -> tuple[int, ...]:
    """Lost rotors of ``case``; ValueError naming the bad case and the allowed ones."""
    if case not in CASES:
        raise ValueError(f"unknown open-loop case {case!r}: allowed cases are "
                         f"{', '.join(CASES)}")
    return CASES[case]


def build_openloop_diagram(case: str, vehicle: VehicleParams,
                           settings: OpenLoopSettings | None = None):
    """Diagram of one case: command source, failure schedule, plant, loggers.

    Returns ``(diagram, handles)`` with handles ``plant``, ``command``,
    ``failure``, ``state_logger``, ``command_logger``.
    """
    lost = check_case(case)
    settings = settings or OpenLoopSettings()
    params = settings.profile if case == "profile" else dc.replace(
        settings.profile, z_amplitude=0.0, roll_amplitude=0.0, pitch_amplitude=0.0,
        yaw_amplitude=0.0)
    period = settings.log_period if case == "profile" else settings.rotor_off_log_period
    command = RotorSpeedProfile(vehicle.hover_rotor_speed(), params, lost)
    return open_loop_diagram(vehicle, command, lost, period, f"openloop_{case}")


def open_loop_diagram(vehicle: VehicleParams, command, lost, period: float, name: str):
    """Plant fed by the source system ``command`` (its ``rotor_speed_command``
    port), the ``lost`` rotors failed from t = 0, and loggers of the state and
    the command every ``period`` s.  Returns ``(diagram, handles)``."""
    builder = DiagramBuilder()
    plant = builder.AddNamedSystem("plant", RotorLossQuadrotor(vehicle))
    command = builder.AddNamedSystem("command", command)
    failures = [RotorFailure(rotors=list(lost), time=0.0, health=0.0)] if lost else []
    failure = builder.AddNamedSystem("failure", FailureSchedule(failures))
    state_logger = builder.AddNamedSystem(
        "state_logger", VectorLogSink(dynamics.STATE_SIZE, period))
    command_logger = builder.AddNamedSystem(
        "command_logger", VectorLogSink(4, period))
    cmd = command.GetOutputPort("rotor_speed_command")
    builder.Connect(cmd, plant.get_rotor_speed_command_input_port())
    builder.Connect(failure.GetOutputPort("rotor_health"),
                    plant.get_rotor_health_input_port())
    builder.Connect(plant.get_state_output_port(), state_logger.get_input_port())
    builder.Connect(cmd, command_logger.get_input_port())
    diagram = builder.Build()
    diagram.set_name(name)
    handles = {"plant": plant, "command": command, "failure": failure,
               "state_logger": state_logger, "command_logger": command_logger}
    return diagram, handles


def initial_state(vehicle: VehicleParams, position, lost_rotors) -> np.ndarray:
    """Level hover at rest at ``position`` [m]; lost rotors already stopped."""
    x0 = np.array(dynamics.hover_state(vehicle, position=tuple(position)))
    for r in lost_rotors:
        x0[dynamics.ROTORS.start + r - 1] = 0.0
    return x0


def simulate_case(case: str, config, settings: OpenLoopSettings | None = None) -> OpenLoopResult:
    """Run one open-loop case in Drake's Simulator and return its logged trajectory.

    Args:
      case: one of :data:`CASES` ("profile", "rotor4", "rotors24", "rotors34",
        "rotors234").
      config: a :class:`rotorloss_drake.config.Config` (its ``vehicle`` is used).
    """
    lost = check_case(case)
    settings = settings or config.openloop
    vehicle = config.vehicle
    diagram, h = build_openloop_diagram(case, vehicle, settings)
    simulator = Simulator(diagram)
    integrator = simulator.get_mutable_integrator()
    integrator.set_target_accuracy(settings.integrator_accuracy)
    integrator.set_maximum_step_size(settings.max_step)
    context = simulator.get_mutable_context()
    plant_context = h["plant"].GetMyMutableContextFromRoot(context)
    h["plant"].set_state(plant_context, initial_state(vehicle, settings.start_position, lost))
    t_final = settings.profile.duration() if case == "profile" else settings.rotor_off_duration
    simulator.Initialize()
    simulator.AdvanceTo(t_final)

    slog = h["state_logger"].FindLog(context)
    clog = h["command_logger"].FindLog(context)
    times = slog.sample_times().copy()
    states = slog.data().T.copy()
    commands = clog.data().T.copy()
    raw = np.array([dynamics.euler_angles(x[dynamics.QUAT].tolist()) for x in states])
    euler = np.unwrap(raw, axis=0) if len(raw) else raw.reshape(0, 3)
    L = settings.profile.interval
    starts = tuple(i * L for i in range(4)) if case == "profile" else ()
    return OpenLoopResult(case=case, lost_rotors=lost, times=times, states=states,
                          commands=commands, euler=euler, interval_starts=starts)


def summarize(result: OpenLoopResult) -> dict:
    """Summary numbers of a run: final roll/pitch/yaw and max |roll| [deg], final altitude [m]."""
    deg = np.degrees(result.euler)
    return {
        "final_time_s": float(result.times[-1]),
        "final_roll_deg": float(deg[-1, 0]),
        "final_pitch_deg": float(deg[-1, 1]),
        "final_yaw_deg": float(deg[-1, 2]),
        "max_abs_roll_deg": float(np.max(np.abs(deg[:, 0]))),
        "final_altitude_m": float(result.states[-1, dynamics.POS][2]),
    }


CSV_COLUMNS = (["t", "x", "y", "z", "vx", "vy", "vz", "qw", "qx", "qy", "qz", "p", "q", "r",
                "O1", "O2", "O3", "O4", "roll", "pitch", "yaw"]
               + [f"O{i}_cmd" for i in range(1, 5)])


def write_csv(result: OpenLoopResult, path) -> None:
    """Write the trajectory as CSV with header :data:`CSV_COLUMNS`.

    Units: t [s]; x, y, z = p_W [m]; vx, vy, vz = v_W [m/s]; q_WB (w, x, y, z);
    p, q, r = w_B [rad/s]; O1..O4 actual and O*_cmd commanded rotor speeds
    [rad/s]; roll, pitch, yaw [deg] (Z-Y-X, unwrapped).
    """
    table = np.column_stack([result.times, result.states, np.degrees(result.euler),
                             result.commands])
    np.savetxt(path, table, delimiter=",", header=",".join(CSV_COLUMNS), comments="",
               fmt="%.9g")


class ConstantRotorCommand(LeafSystem):
    """Constant rotor-speed command [rad/s] on a named port.

    .. pydrake_system::

        name: ConstantRotorCommand
        output_ports:
        - rotor_speed_command
    """

    def __init__(self, speeds):
        super().__init__()
        self._speeds = np.asarray(speeds, dtype=float)
        self.DeclareVectorOutputPort("rotor_speed_command", 4,
                                     lambda ctx, out: out.SetFromVector(self._speeds))


def equilibrium_open_loop(failed, config, duration: float = 5.0, lam=None,
                          level_start: bool = False):
    """From the relaxed hover of ``failed``, hold its rotor speeds (no
    feedback) for ``duration`` s (paper Figs. 12-13).  Returns (t, x (17, N),
    equilibrium).

    ``level_start``: start level (roll = pitch = 0) with the equilibrium's
    body rates and rotor speeds - the paper's Figs. 12-13 appear to start
    so (their roll and pitch oscillate); from the exact equilibrium
    attitude the Z-Y-X roll and pitch are constant."""
    from .equilibrium import equilibrium_state, solve_equilibrium
    eq = solve_equilibrium(failed, config.vehicle, lam)
    d, h = open_loop_diagram(config.vehicle, ConstantRotorCommand(eq.rotor_speeds),
                             eq.case.failed, 0.005, "equilibrium_open_loop")
    sim = Simulator(d)
    sim.get_mutable_integrator().set_target_accuracy(1e-6)
    ctx = sim.get_mutable_context()
    x0 = equilibrium_state(eq, (0.0, 0.0, 3.0), config.vehicle)
    if level_start:
        x0[3:6] = 0.0
        x0[6:10] = [1.0, 0.0, 0.0, 0.0]
    h["plant"].GetMyContextFromRoot(ctx).SetContinuousState(x0)
    sim.Initialize()
    sim.AdvanceTo(duration)
    lg = h["state_logger"].FindLog(ctx)
    return lg.sample_times(), lg.data(), eq
