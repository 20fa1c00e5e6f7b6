"""What the position loop's additions cost per 500 Hz sample (issues 22, 23):
the closed loop with rotor 4 lost, 10 s toward (1.5, -1, 3), in four forms -
the default, without the integral action (``ki_xy = ki_z = 0``), without the
four-rotor jerk limit (``max_jerk_xy = 0``), and without either - each
flown ``--repeats`` times interleaved (a slow moment of the machine hits
every form alike), the best kept.  Printed: real-time factor, microseconds
per sample and the ratio to the default form's RTF.  Ratios are printed,
never asserted.  Run:
    python benchmarks/bench_loop_features.py [--repeats 3]
"""

import argparse
import copy
import time

from rotorloss_drake.builders import build_closed_loop
from rotorloss_drake.config import Config
from rotorloss_drake.run import start_simulator
from rotorloss_drake.simulate import start_state

DURATION = 10.0  # [s] simulated
GOAL = (1.5, -1.0, 3.0)  # [m]


def _rtf(cfg) -> float:
    d, h = build_closed_loop(cfg, initial_failed=(4,), goal=GOAL, log=False)
    sim, _ = start_simulator(cfg, d, h, start_state(cfg, (0.0, 0.0, 3.0), (4,)))
    sim.Initialize()
    t0 = time.perf_counter()
    sim.AdvanceTo(DURATION)
    return DURATION / (time.perf_counter() - t0)


def forms() -> dict:
    base = Config()
    out = {"default": base}
    c = copy.deepcopy(base)
    c.controller.position.ki_xy = c.controller.position.ki_z = 0.0
    out["no integral action"] = c
    c = copy.deepcopy(base)
    c.controller.position.max_jerk_xy = 0.0
    out["no jerk limit"] = c
    c = copy.deepcopy(out["no integral action"])
    c.controller.position.max_jerk_xy = 0.0
    out["neither"] = c
    return out


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--repeats", type=int, default=3)
    a = ap.parse_args(argv)
    fs = forms()
    for cfg in fs.values():  # designs into the caches
        _rtf(cfg)
    best = {k: 0.0 for k in fs}
    for _ in range(a.repeats):
        for k, cfg in fs.items():
            best[k] = max(best[k], _rtf(cfg))
    rate = Config().controller.rate_hz
    for k, r in best.items():
        print(f"{k:<20} RTF {r:6.1f}  {1e6 / (rate * r):7.1f} us per sample  "
              f"x{r / best['default']:.2f} the default's RTF")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
