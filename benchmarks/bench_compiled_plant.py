"""The compiled plant (``simulation.compiled_plant``, rotorloss_drake.codegen)
against the Python plant, in this process (issue 23).

1. One closed-loop flight, rotor 4 lost at 0.5 s, 20 s (``simulate_flight``).
2. A batched loss flight: 64 vehicles losing rotor 4 at 0.5-1.5 s, 5 s each
   (``batch.losses.fly_losses``).

Each is flown with the Python plant and with the kernel, interleaved, best
of ``--repeats``; printed: the wall times, their ratio and the largest
difference of the states [m and others].  The kernel is generated and
compiled before the timing (a fresh process pays that once: see
``bench_cli_simulate.py --compiled`` for what a command waits).  Ratios are
printed, never asserted.  Run:
    python benchmarks/bench_compiled_plant.py [--repeats 3]
"""

import argparse
import time

import numpy as np

from rotorloss_drake import codegen, dynamics
from rotorloss_drake.batch import losses
from rotorloss_drake.config import Config
from rotorloss_drake.failure import RotorFailure
from rotorloss_drake.simulate import simulate_flight

N = 64


def config(compiled: bool) -> Config:
    c = Config()
    c.simulation.compiled_plant = compiled
    return c


def single(compiled: bool):
    return simulate_flight(config(compiled), goal=(1.5, -1.0, 3.0),
                           failures=[RotorFailure([4], 0.5)], duration=20.0).x


def batch(compiled: bool):
    c = config(compiled)
    x0 = np.array(dynamics.hover_state(c.vehicle, (0.0, 0.0, 3.0)))
    starts = np.repeat(x0[None, :], N, 0)
    starts[:, 3] = np.linspace(0.0, 1.0, N)
    flights = losses.fly_losses(c, (4,), starts, np.tile([1.5, -1.0, 3.0], (N, 1)),
                                np.linspace(0.5, 1.5, N), [0.1] * N, [5.0] * N)
    return np.hstack([f.x for f in flights])


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeats", type=int, default=3)
    a = ap.parse_args()
    codegen.kernels()
    for label, fly in (("one flight, rotor 4 lost in flight, 20 s", single),
                       (f"a batch of {N} loss flights, 5 s", batch)):
        best, out = {False: np.inf, True: np.inf}, {}
        fly(False)  # designs into the caches
        for _ in range(a.repeats):
            for compiled in (False, True):
                t0 = time.perf_counter()
                out[compiled] = fly(compiled)
                best[compiled] = min(best[compiled], time.perf_counter() - t0)
        diff = float(np.max(np.abs(out[False] - out[True])))
        print(f"{label}: Python plant {best[False]:.3f} s, compiled {best[True]:.3f} s, "
              f"ratio {best[False] / best[True]:.2f}; largest difference {diff:.1e}")


if __name__ == "__main__":
    main()
