"""What a Python system costs per 500 Hz sample before it computes anything
(issue 23: would compiled laws pay?).

The plant (the project's ``RotorLossQuadrotor``) behind a C++
``ZeroOrderHold`` at ``controller.rate_hz``, RK2 at 2 ms steps, its command a
constant source passed through ``k`` trivial Python systems (one output
callback each: ``Eval`` of the input, ``SetFromVector``), with ``u`` trivial
Python periodic updates (``Eval`` of the input into a discrete state) at the
same period.  Printed: microseconds per sample for each (k, u), the
per-callback and per-update slopes, and the resulting floor of the closed
loop, whose sample has 8 output callbacks of the chain (the position
controller's demand and force, the attitude controller, the mixer's thrusts,
speeds and saturation, the switch's command and saturation) and 2 updates
(position controller, detector) beside the plant: what remains of a sample
if every law's arithmetic took no time at all.  Compare with the closed
loop's microseconds per sample from ``bench_closed_loop.py`` in the same
run.  Ratios and costs are printed, never asserted.  Run:
    python benchmarks/bench_callback_floor.py [--repeats 3]
"""

import argparse
import time

import numpy as np
from pydrake.systems.analysis import ApplySimulatorConfig, Simulator
from pydrake.systems.framework import DiagramBuilder, LeafSystem
from pydrake.systems.primitives import ConstantVectorSource, ZeroOrderHold

from rotorloss_drake import dynamics
from rotorloss_drake.builders import build_closed_loop
from rotorloss_drake.config import Config
from rotorloss_drake.plant import RotorLossQuadrotor
from rotorloss_drake.run import start_simulator
from rotorloss_drake.simulate import start_state

DURATION = 10.0  # [s] simulated
CHAIN_CALLBACKS, LOOP_UPDATES = 8, 2  # of the closed loop's sample (see the docstring)


class _Pass(LeafSystem):
    """y = u: one output callback, one Eval."""

    def __init__(self):
        super().__init__()
        self._in = self.DeclareVectorInputPort("u", 4)
        self.DeclareVectorOutputPort("y", 4, self._calc)

    def _calc(self, context, output):
        output.SetFromVector(self._in.Eval(context))


class _Update(LeafSystem):
    """A periodic discrete update that stores its input."""

    def __init__(self, period):
        super().__init__()
        self._in = self.DeclareVectorInputPort("u", 4)
        self._s = self.DeclareDiscreteState(4)
        self.DeclarePeriodicDiscreteUpdateEvent(period, 0.0, self._update)

    def _update(self, context, discrete_state):
        discrete_state.set_value(self._s, self._in.Eval(context))


def us_per_sample(cfg, k: int, u: int) -> float:
    vp = cfg.vehicle
    b = DiagramBuilder()
    plant = b.AddSystem(RotorLossQuadrotor(vp))
    cmd = b.AddSystem(ConstantVectorSource(np.full(4, vp.hover_rotor_speed())))
    health = b.AddSystem(ConstantVectorSource(np.ones(4)))
    hold = b.AddSystem(ZeroOrderHold(cfg.controller.period, 4))
    b.Connect(health.get_output_port(), plant.get_rotor_health_input_port())
    src = cmd.get_output_port()
    for _ in range(k):
        s = b.AddSystem(_Pass())
        b.Connect(src, s.get_input_port())
        src = s.get_output_port()
    b.Connect(src, hold.get_input_port())
    for _ in range(u):
        s = b.AddSystem(_Update(cfg.controller.period))
        b.Connect(src, s.get_input_port())
    b.Connect(hold.get_output_port(), plant.get_rotor_speed_command_input_port())
    sim = Simulator(b.Build())
    ApplySimulatorConfig(cfg.simulation.simulator, sim)
    plant.GetMyContextFromRoot(sim.get_mutable_context()).SetContinuousState(
        dynamics.hover_state(vp, (0.0, 0.0, 3.0)))
    sim.Initialize()
    t0 = time.perf_counter()
    sim.AdvanceTo(DURATION)
    return 1e6 * (time.perf_counter() - t0) / (DURATION / cfg.controller.period)


def loop_us_per_sample(cfg) -> float:
    """The closed loop, rotor 4 lost, 10 s toward (1.5, -1, 3), no loggers."""
    d, h = build_closed_loop(cfg, initial_failed=(4,), goal=(1.5, -1.0, 3.0), log=False)
    sim, _ = start_simulator(cfg, d, h, start_state(cfg, (0.0, 0.0, 3.0), (4,)))
    sim.Initialize()
    t0 = time.perf_counter()
    sim.AdvanceTo(DURATION)
    return 1e6 * (time.perf_counter() - t0) / (DURATION / cfg.controller.period)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeats", type=int, default=3)
    a = ap.parse_args(argv)
    if a.repeats < 1:
        ap.error(f"--repeats must be at least 1, got {a.repeats}")
    cfg = Config()
    forms = [(0, 0), (1, 0), (5, 0), (10, 0), (0, 1), (0, 3), (CHAIN_CALLBACKS, LOOP_UPDATES)]
    loop_us_per_sample(cfg)  # designs into the caches
    best = {f: float("inf") for f in forms}
    loop = float("inf")
    for _ in range(a.repeats):  # interleaved, the best kept
        for f in forms:
            best[f] = min(best[f], us_per_sample(cfg, *f))
        loop = min(loop, loop_us_per_sample(cfg))
    for (k, u), t in best.items():
        print(f"  plant + {k:2d} trivial output callbacks + {u} trivial updates: "
              f"{t:6.1f} us/sample")
    per_cb = (best[(10, 0)] - best[(0, 0)]) / 10
    per_up = (best[(0, 3)] - best[(0, 0)]) / 3
    floor = best[(CHAIN_CALLBACKS, LOOP_UPDATES)]
    rate = cfg.controller.rate_hz
    print(f"  per output callback {per_cb:.2f} us, per update {per_up:.2f} us")
    print(f"  the closed loop's floor ({CHAIN_CALLBACKS} callbacks, {LOOP_UPDATES} updates, "
          f"no arithmetic): {floor:.1f} us/sample = RTF {1e6 / (rate * floor):.1f}")
    print(f"  the closed loop, rotor 4 lost: {loop:.1f} us/sample = RTF {1e6 / (rate * loop):.1f}; "
          f"the laws' own work {loop - floor:.1f} us ({(loop - floor) / loop:.0%} of a sample)")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
