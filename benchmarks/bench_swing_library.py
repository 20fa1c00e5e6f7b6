"""The transition envelope's swing library (its 12 flights: rotors 1-4 lost
from hover and two cruise speeds), flown one by one (as the library does) and
batched (envelope.fly_swings(batched=True), up to ``simulation.batch_size``
per diagram), in this process, without the persistent cache.  Prints both
wall times, their ratio and the largest difference between the two
libraries' swings [m] (round-off: the flights lose their rotors at the same
time and end together).  Run:
    python benchmarks/bench_swing_library.py
"""

import time

import numpy as np

from rotorloss_drake import envelope
from rotorloss_drake.config import Config


def fly(config, batched):
    lib = envelope.SwingLibrary.__new__(envelope.SwingLibrary)
    t0 = time.perf_counter()
    state = lib._fly(config, None, envelope.DURATION, batched)
    return time.perf_counter() - t0, state


def main():
    cfg = Config()
    fly(cfg, True)  # designs made, imports done
    t_one, a = fly(cfg, False)
    t_batch, b = fly(cfg, True)
    worst = max(max(float(np.max(np.abs(a["flights"][k].d - b["flights"][k].d))),
                    abs(a["flights"][k].altitude_lost_m - b["flights"][k].altitude_lost_m))
                for k in a["flights"])
    print(f"swing library, {len(a['flights'])} flights: one by one {t_one:.2f} s, "
          f"batched {t_batch:.2f} s, ratio {t_batch / t_one:.2f}; largest difference "
          f"{worst:.1e} m")


if __name__ == "__main__":
    main()
