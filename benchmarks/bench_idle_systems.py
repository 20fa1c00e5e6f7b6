"""What an idle system costs a 500 Hz loop (issue 23): would one system
holding every lost-rotor set's design pay?

The residual detector's diagram holds an attitude controller and a mixer
for each of the eleven lost-rotor sets it may decide (39 systems against
the oracle's 12), and only the detected set's chain is evaluated (Drake
pulls inputs lazily).  What the others still cost is Drake's bookkeeping
per system and step (contexts, time and state change notices, cache
invalidation) and, for a controller with integral action, its periodic
update.  Measured two ways, each as a ratio in this run:

- Drake's C++ ``QuadrotorPlant`` + LQR behind a 500 Hz ``ZeroOrderHold``
  (RK2 at 2 ms, the project's integrator) with k idle C++ ``MatrixGain``
  systems reading the plant's state: the per-system cost with no Python;
- the project's closed loop, rotor 4 lost in flight at 0.5 s (oracle
  detector, no loggers), built with ``extra_cases`` = the lost-rotor sets
  without integral action, and then the two opposing pairs (integral
  action): what idle Python systems cost the loop a user flies.

Printed: RTF per variant (median of the rounds) and the slowdown per idle
system [us/sample].  Never asserted.  Run:
    python benchmarks/bench_idle_systems.py [--rounds 3]
"""

import argparse
import statistics
import time

import numpy as np
from pydrake.examples import QuadrotorPlant, StabilizingLQRController
from pydrake.systems.analysis import ApplySimulatorConfig, Simulator, SimulatorConfig
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import MatrixGain, ZeroOrderHold

from rotorloss_drake.builders import build_closed_loop
from rotorloss_drake.config import Config
from rotorloss_drake.failure import RotorFailure
from rotorloss_drake.run import start_simulator
from rotorloss_drake.simulate import start_state

RATE = 500.0  # [Hz]


def cpp_rtf(n_idle: int, duration: float = 20.0) -> float:
    b = DiagramBuilder()
    p = b.AddSystem(QuadrotorPlant())
    c = b.AddSystem(StabilizingLQRController(p, [0, 0, 1]))
    z = b.AddSystem(ZeroOrderHold(1.0 / RATE, 4))
    b.Connect(p.get_output_port(0), c.get_input_port())
    b.Connect(c.get_output_port(), z.get_input_port())
    b.Connect(z.get_output_port(), p.get_input_port(0))
    for _ in range(n_idle):
        g = b.AddSystem(MatrixGain(np.ones((4, 12))))
        b.Connect(p.get_output_port(0), g.get_input_port())
    sim = Simulator(b.Build())
    ApplySimulatorConfig(SimulatorConfig(integration_scheme="runge_kutta2",
                                         max_step_size=1.0 / RATE, use_error_control=False), sim)
    sim.get_mutable_context().SetContinuousState(np.r_[0.1, 0.0, 1.0, np.zeros(9)])
    sim.Initialize()
    t = time.perf_counter()
    sim.AdvanceTo(duration)
    return duration / (time.perf_counter() - t)


def loop_rtf(extra, duration: float = 10.0):
    cfg = Config()
    d, h = build_closed_loop(cfg, failures=[RotorFailure([4], 0.5)], goal=(1.5, -1.0, 3.0),
                             extra_cases=extra, log=False)
    sim, _ = start_simulator(cfg, d, h, start_state(cfg, (0.0, 0.0, 3.0), []))
    sim.AdvanceTo(1.0)
    t = time.perf_counter()
    sim.AdvanceTo(1.0 + duration)
    return duration / (time.perf_counter() - t), len(d.GetSystems())


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--rounds", type=int, default=3)
    a = ap.parse_args(argv)
    cpp = {k: [] for k in (0, 10, 30)}
    variants = {"rotor 4 in flight": (),
                "+ 7 idle sets without integral": [(1,), (2,), (3,), (1, 2, 3), (1, 2, 4),
                                                   (1, 3, 4), (2, 3, 4)],
                "+ 2 idle pairs with integral": [(1, 3), (2, 4)]}
    loop = {k: [] for k in variants}
    sizes = {}
    for _ in range(a.rounds):  # interleaved, so the machine's load falls on all alike
        for k in cpp:
            cpp[k].append(cpp_rtf(k))
        for k, extra in variants.items():
            rtf, sizes[k] = loop_rtf(extra)
            loop[k].append(rtf)
    print(f"500 Hz loops, median of {a.rounds} round(s); us/sample = 1e6 / (RTF x {RATE:.0f})")
    base = 1e6 / (statistics.median(cpp[0]) * RATE)
    for k, v in cpp.items():
        us = 1e6 / (statistics.median(v) * RATE)
        per = (us - base) / k if k else 0.0
        print(f"  C++ quadrotor + {k:2d} idle C++ systems   RTF {statistics.median(v):7.1f}"
              f"   {us:6.1f} us/sample   {per:5.2f} us per idle system")
    base = 1e6 / (statistics.median(loop["rotor 4 in flight"]) * RATE)
    for k, v in loop.items():
        us = 1e6 / (statistics.median(v) * RATE)
        extra = sizes[k] - sizes["rotor 4 in flight"]
        per = (us - base) / extra if extra else 0.0
        print(f"  {k:32s} {sizes[k]:2d} systems  RTF {statistics.median(v):6.2f}"
              f"   {us:6.1f} us/sample   {per:5.2f} us per idle system")


if __name__ == "__main__":
    main()
