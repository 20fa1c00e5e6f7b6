"""Closed-loop simulation speed, as ratios against Drake's C++ quadrotor loop
measured in the same process (issue 3).

(a) Four healthy rotors recovering to a hover from a perturbed start:
    our diagram vs Drake's C++ QuadrotorPlant + StabilizingLQRController.
    ratio = RTF_ours / RTF_drake (target >= 0.25).
(b) Our one-rotor-loss flight to (1.5, -1, 3) for 10 s: real-time factor,
    derivative evaluations and integrator steps (the cost of the spin).

Run: python benchmarks/bench_closed_loop.py [--repeats N]
"""

import argparse
import time

import numpy as np
from pydrake.examples import QuadrotorPlant, StabilizingLQRController
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder

from rotorloss_drake.builders import build_closed_loop
from rotorloss_drake.run import start_simulator
from rotorloss_drake.config import Config
from rotorloss_drake.simulate import start_state

DURATION = 10.0  # [s] simulated
PERTURB_POS = np.array([0.5, -0.4, -0.4])  # [m] from the hover point (0, 0, 3)
PERTURB_RATES = np.array([1.0, -1.0, 0.5])  # [rad/s]


def _timed(sim, duration):
    integ = sim.get_mutable_integrator()
    integ.ResetStatistics()
    sim.Initialize()
    t0 = time.perf_counter()
    sim.AdvanceTo(duration)
    wall = time.perf_counter() - t0
    return {"rtf": duration / wall, "wall_s": wall,
            "derivative_evals": integ.get_num_derivative_evaluations(),
            "steps": integ.get_num_steps_taken(),
            "us_per_derivative": 1e6 * wall / max(integ.get_num_derivative_evaluations(), 1)}


def drake_reference():
    b = DiagramBuilder()
    plant = b.AddNamedSystem("plant", QuadrotorPlant())
    ctrl = b.AddNamedSystem("lqr", StabilizingLQRController(plant, [0.0, 0.0, 3.0]))
    b.Connect(plant.get_output_port(0), ctrl.get_input_port())
    b.Connect(ctrl.get_output_port(), plant.get_input_port(0))
    d = b.Build()
    sim = Simulator(d)
    ctx = sim.get_mutable_context()
    x0 = np.zeros(12)
    x0[0:3] = np.array([0.0, 0.0, 3.0]) + PERTURB_POS
    x0[9:12] = PERTURB_RATES  # rpy rates at level attitude = body rates
    plant.GetMyContextFromRoot(ctx).SetContinuousState(x0)
    r = _timed(sim, DURATION)
    r["final_error_m"] = float(np.linalg.norm(
        plant.GetMyContextFromRoot(ctx).get_continuous_state_vector().CopyToVector()[0:3]
        - [0, 0, 3]))
    return r


def ours(failed=(), goal=(0.0, 0.0, 3.0), perturb=True):
    cfg = Config()
    d, h = build_closed_loop(cfg, initial_failed=failed, goal=goal, log=False)
    x0 = start_state(cfg, (0.0, 0.0, 3.0), failed)
    if perturb:
        x0[0:3] += PERTURB_POS
        x0[10:13] += PERTURB_RATES
    sim, ctx = start_simulator(cfg, d, h, x0)
    r = _timed(sim, DURATION)
    p = h.plant.GetMyContextFromRoot(ctx).get_continuous_state_vector().CopyToVector()[0:3]
    r["final_error_m"] = float(np.linalg.norm(p - goal))
    return r


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeats", type=int, default=3)
    args = ap.parse_args()
    best = lambda f: max((f() for _ in range(args.repeats)), key=lambda r: r["rtf"])  # noqa
    ref = best(drake_reference)
    nom = best(ours)
    one = best(lambda: ours((4,), (1.5, -1.0, 3.0), perturb=False))
    print("(a) healthy recovery to hover, 10 s simulated, default RK3 (accuracy 1e-4)")
    for name, r in (("Drake C++ QuadrotorPlant + LQR", ref), ("rotorloss_drake nominal", nom)):
        print(f"  {name:<32} RTF {r['rtf']:8.1f}  steps {r['steps']:6d}  derivs "
              f"{r['derivative_evals']:6d}  {r['us_per_derivative']:6.1f} us/deriv  "
              f"final error {r['final_error_m']:.3f} m")
    print(f"  ratio RTF_ours / RTF_drake = {nom['rtf'] / ref['rtf']:.3f}  (target >= 0.25)")
    print(f"  cost per derivative: ours / drake = "
          f"{nom['us_per_derivative'] / ref['us_per_derivative']:.1f}")
    print("(b) rotor 4 lost, flight to (1.5, -1, 3), 10 s simulated")
    print(f"  RTF {one['rtf']:.1f}  steps {one['steps']}  derivs {one['derivative_evals']}  "
          f"{one['us_per_derivative']:.1f} us/deriv  final error {one['final_error_m']:.3f} m")
    print(f"  steps ratio spinning / healthy = {one['steps'] / nom['steps']:.2f};  "
          f"RTF ratio = {one['rtf'] / nom['rtf']:.3f}")


if __name__ == "__main__":
    main()
