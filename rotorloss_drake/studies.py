"""Open-loop flights at an equilibrium's constant inputs (paper Figs. 12-13)."""

import numpy as np
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder, LeafSystem
from pydrake.systems.primitives import LogVectorOutput

from .config import Config
from .equilibrium import equilibrium_state, solve_equilibrium
from .failure import FailureSchedule, RotorFailure
from .plant import RotorLossQuadrotor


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


def equilibrium_open_loop(failed, config: Config, duration: float = 5.0, lam=None,
                          level_start: bool = False):
    """From the relaxed hover of ``failed``, hold its rotor speeds (no
    feedback) for ``duration`` s.  Returns (t, x (17, N), equilibrium).

    ``level_start``: start level (roll = pitch = 0) with the equilibrium's
    body rates and rotor speeds - the paper's Figs. 12-13 appear to start
    so (their roll and pitch oscillate); from the exact equilibrium
    attitude the Z-Y-X roll and pitch are constant."""
    eq = solve_equilibrium(failed, config.vehicle, lam)
    b = DiagramBuilder()
    plant = b.AddNamedSystem("plant", RotorLossQuadrotor(config.vehicle))
    cmd = b.AddNamedSystem("command", ConstantRotorCommand(eq.rotor_speeds))
    sched = b.AddNamedSystem("failure_schedule",
                             FailureSchedule([RotorFailure(list(eq.case.failed), 0.0)]))
    b.Connect(cmd.GetOutputPort("rotor_speed_command"), plant.get_rotor_speed_command_input_port())
    b.Connect(sched.GetOutputPort("rotor_health"), plant.get_rotor_health_input_port())
    log = LogVectorOutput(plant.get_state_output_port(), b, 0.005)
    d = b.Build()
    d.set_name("equilibrium_open_loop")
    sim = Simulator(d)
    sim.get_mutable_integrator().set_target_accuracy(1e-6)
    ctx = sim.get_mutable_context()
    x0 = equilibrium_state(eq, (0.0, 0.0, 3.0), config.vehicle)
    if level_start:
        x0[3:6] = 0.0
        x0[6:10] = [1.0, 0.0, 0.0, 0.0]
    plant.GetMyContextFromRoot(ctx).SetContinuousState(x0)
    sim.Initialize()
    sim.AdvanceTo(duration)
    lg = log.FindLog(ctx)
    return lg.sample_times(), lg.data(), eq
