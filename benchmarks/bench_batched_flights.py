"""Batched flights (issue 23, rotorloss_drake.batch) against flights one by
one, in one run (ratios only; the machine's other load shows in the times).

1. FLYs of rotor 4 lost from the converged hover, 1 m steps for 3 s:
   ``BatchedFlyer`` with N in one diagram against N ``ClosedLoopFlyer``
   flights, per flight.
2. The FLY library (calibration and library flights) of rotor 4 lost and
   of four rotors, persistent cache off: ``simulation.batch_size`` 16
   against 1.
3. The README's main job as a user runs it, ``rotorloss mission --failed 4
   --failure-time 15 --json --quiet --no-cache`` (fresh subprocesses,
   wall clock): the default against a configuration file with
   ``simulation.batch_size: 1``; and whether the two JSONs agree (the
   outcome, and the largest difference of any number).

    python benchmarks/bench_batched_flights.py [--rounds 1] [--skip-cli]
"""

import argparse
import dataclasses as dc
import json
import math
import os
import statistics
import subprocess
import sys
import tempfile
import time

import numpy as np

ARGV = ["mission", "--failed", "4", "--failure-time", "15", "--json", "--quiet", "--no-cache"]
RUN = "import sys; from rotorloss_drake.cli import main; sys.exit(main(sys.argv[1:]))"
WALL_TIME = {"replan_time_s", "calibration_time_s", "planning_time_s"}


def flights(sizes=(1, 4, 16, 64), horizon=3.0):
    from rotorloss_drake.config import Config
    from rotorloss_drake.planning.batched_flyer import BatchedFlyer
    from rotorloss_drake.planning.flyer import ClosedLoopFlyer
    cfg = Config()
    single = ClosedLoopFlyer(cfg, (4,))
    _, _, start = single.simulate(single.hover_node((0.0, 0.0)), (0.0, 0.0), 3.0)
    t0 = time.perf_counter()
    for a in (0.0, 2.0, 4.0):
        single.simulate(start, (math.cos(a), math.sin(a)), horizon)
    one = (time.perf_counter() - t0) / 3
    print(f"1. one FLY of {horizon:g} s in the ordinary diagram: {one:.3f} s")
    for n in sizes:
        fb = BatchedFlyer(cfg, (4,), n=n)
        steps = [(math.cos(a), math.sin(a)) for a in 2 * math.pi * np.arange(n) / n]
        t0 = time.perf_counter()
        fb.simulate([start] * n, steps, horizon)
        dt = time.perf_counter() - t0
        print(f"   batch of {n:3d}: {dt:.3f} s, {dt / n:.4f} s per flight, "
              f"{one * n / dt:5.1f}x the flights one by one")


def libraries():
    from rotorloss_drake import cache
    from rotorloss_drake.config import Config
    from rotorloss_drake.planning.flyer import ClosedLoopFlyer
    from rotorloss_drake.planning.steer import FlyLibrary
    base = Config()
    with cache.disabled():
        for failed in ((4,), ()):
            dt = {}
            for size in (1, 16):
                cfg = dc.replace(base, simulation=dc.replace(base.simulation, batch_size=size))
                p = cfg.planner
                t0 = time.perf_counter()
                FlyLibrary(ClosedLoopFlyer(cfg, failed), p.rrt.step, p.directions,
                           p.calibration_time)
                dt[size] = time.perf_counter() - t0
            label = ",".join(map(str, failed)) or "none"
            print(f"2. FLY library, rotors {label:4s} lost: one by one {dt[1]:.2f} s, batched "
                  f"{dt[16]:.2f} s, ratio {dt[16] / dt[1]:.2f}")


def _numbers(d, path=""):
    if isinstance(d, dict):
        for k, v in d.items():
            if k not in WALL_TIME:
                yield from _numbers(v, f"{path}.{k}")
    elif isinstance(d, list):
        for i, v in enumerate(d):
            yield from _numbers(v, f"{path}[{i}]")
    elif isinstance(d, (int, float)) and not isinstance(d, bool):
        yield path, float(d)
    else:
        yield path, d


def _run(extra):
    t0 = time.perf_counter()
    p = subprocess.run([sys.executable, "-c", RUN, *ARGV, *extra], capture_output=True,
                       text=True, check=False)
    wall = time.perf_counter() - t0
    if p.returncode != 0:
        raise SystemExit(f"rotorloss {' '.join(ARGV)} failed ({p.returncode}): {p.stderr}")
    return wall, json.loads(p.stdout)


def cli(rounds: int):
    with tempfile.TemporaryDirectory() as tmp:
        one = os.path.join(tmp, "one_by_one.yaml")
        with open(one, "w") as f:
            f.write("simulation:\n  batch_size: 1\n")
        walls = {"one by one": [], "batched": []}
        outs = {}
        for _ in range(rounds):
            for label, extra in (("one by one", ["--config", one]), ("batched", [])):
                w, out = _run(extra)
                walls[label].append(w)
                outs[label] = out
    a, b = dict(_numbers(outs["one by one"])), dict(_numbers(outs["batched"]))
    same_keys = a.keys() == b.keys()
    diff = max((abs(a[k] - b[k]) for k in a if k in b and isinstance(a[k], float)
                and isinstance(b[k], float) and math.isfinite(a[k]) and math.isfinite(b[k])),
               default=0.0)
    other = [k for k in a if k in b and not isinstance(a[k], float) and a[k] != b[k]]
    m1, m2 = statistics.median(walls["one by one"]), statistics.median(walls["batched"])
    print(f"3. `rotorloss {' '.join(ARGV)}`, median of {rounds}: one by one {m1:.1f} s, "
          f"batched {m2:.1f} s, ratio {m2 / m1:.2f}")
    print(f"   same fields: {same_keys}; non-numbers that differ: {other or 'none'}; "
          f"largest difference of a number: {diff:.3g}")


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--rounds", type=int, default=1)
    ap.add_argument("--skip-cli", action="store_true")
    a = ap.parse_args()
    flights()
    libraries()
    if not a.skip_cli:
        cli(a.rounds)


if __name__ == "__main__":
    main()
