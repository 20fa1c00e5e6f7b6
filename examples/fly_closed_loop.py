"""Build the closed-loop diagram for a lost rotor and fly it with Drake's Simulator.

    python examples/fly_closed_loop.py --failed 4 --goal 1.5 -1 3
"""

import argparse

import numpy as np
from pydrake.systems.analysis import ApplySimulatorConfig, Simulator

from rotorloss_drake.builders import build_closed_loop, set_initial_conditions
from rotorloss_drake.config import Config
from rotorloss_drake.simulate import start_state


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--failed", type=int, nargs="*", default=[4])
    ap.add_argument("--goal", type=float, nargs=3, default=(1.5, -1.0, 3.0))
    ap.add_argument("--duration", type=float, default=10.0)
    args = ap.parse_args()
    config = Config()
    diagram, parts = build_closed_loop(config, initial_failed=args.failed, goal=args.goal)
    simulator = Simulator(diagram)
    # The integrator is data: Drake's SimulatorConfig (RK2 at the 2 ms controller period).
    ApplySimulatorConfig(config.simulation.simulator, simulator)
    context = simulator.get_mutable_context()
    set_initial_conditions(diagram, parts, context, start_state(config, (0, 0, 3), args.failed))
    simulator.AdvanceTo(args.duration)
    x = parts.plant.get_state_output_port().Eval(parts.plant.GetMyContextFromRoot(context))
    print(f"diagram {diagram.get_name()!r}: {len(diagram.GetSystems())} systems")
    print(f"final position {np.round(x[0:3], 3)}, error "
          f"{np.linalg.norm(x[0:3] - args.goal):.3f} m, yaw rate {x[12]:.2f} rad/s")


if __name__ == "__main__":
    main()
