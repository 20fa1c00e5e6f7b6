"""What sensing and failure detection cost per flight (issue 10), measured in
the same run: a 10 s hover flight with rotor 4 lost at 1 s, flown

- noiseless with the oracle detector (the reference, the paper's path);
- on noisy sensors with the oracle;
- on noisy sensors with the attitude filter, oracle;
- on noisy sensors with the residual detector;
- noiseless with the residual detector.

Designs are cached before timing (one warm-up flight each).  Printed: the
wall time of each and its ratio to the reference, and the residual
detector's own update cost per call (timed around its update).  Ratios are
printed, never asserted.  Run:

    python benchmarks/bench_detection.py [--repeats 3] [--duration 10]
"""

import argparse
import time

from rotorloss_drake.config import Config
from rotorloss_drake.failure import RotorFailure
from rotorloss_drake.simulate import simulate_flight

VARIANTS = (("oracle, noiseless (reference)", "oracle", False, False),
            ("oracle, noisy sensors", "oracle", True, False),
            ("oracle, noisy sensors + attitude filter", "oracle", True, True),
            ("residual, noisy sensors", "residual", True, False),
            ("residual, noiseless", "residual", False, False))


def _config(detector, noise, filt):
    cfg = Config()
    cfg.controller.detector = detector
    cfg.sensors.enabled = noise
    cfg.sensors.attitude_filter = filt
    return cfg


def _fly(cfg, duration):
    return simulate_flight(cfg, goal=(0, 0, 3), failures=[RotorFailure([4], 1.0)],
                           duration=duration)


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--duration", type=float, default=10.0)
    a = ap.parse_args()
    best = {}
    for _name, det, noise, filt in VARIANTS:
        _fly(_config(det, noise, filt), 1.5)  # designs into the cache
    for _ in range(a.repeats):  # interleaved: a slow moment hits every variant alike
        for name, det, noise, filt in VARIANTS:
            t0 = time.perf_counter()
            _fly(_config(det, noise, filt), a.duration)
            best[name] = min(best.get(name, 1e9), time.perf_counter() - t0)
    ref = best[VARIANTS[0][0]]
    print(f"{a.duration:g} s flight, rotor 4 lost at 1 s, best of {a.repeats}:")
    for name, *_ in VARIANTS:
        print(f"  {name:<42} {best[name]:6.2f} s   {best[name] / ref:5.2f}x")
    # The detector's own update, timed around it.
    from rotorloss_drake.control import fdi
    calls, spent = [0], [0.0]
    orig = fdi.ResidualDetector._update

    def timed(self, context, ds):
        t0 = time.perf_counter()
        try:
            return orig(self, context, ds)
        finally:
            calls[0] += 1
            spent[0] += time.perf_counter() - t0
    fdi.ResidualDetector._update = timed
    t0 = time.perf_counter()
    _fly(_config("residual", True, False), a.duration)
    total = time.perf_counter() - t0
    fdi.ResidualDetector._update = orig
    print(f"  residual detector update: {1e6 * spent[0] / calls[0]:.0f} us per call, "
          f"{calls[0]} calls, {100 * spent[0] / total:.0f} % of that flight's wall time")


if __name__ == "__main__":
    main()
