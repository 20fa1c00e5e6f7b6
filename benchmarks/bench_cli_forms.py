"""The README's main job and ``rotorloss simulate`` in the controller's forms
(issue 23; docs/control.md section 8, "Session 29"), as a user runs them:
each run a fresh subprocess, timed by its wall clock, in one warm cache.

Forms: the default (separate controller systems); ``fused``
(``simulation.fused_controller: true``); ``fast`` (examples/configs/fast.yaml:
fused, the sample and the plant compiled by numba).  A first run of each
form fills the cache folder (``ROTORLOSS_CACHE_DIR``, a temporary one) and
numba's machine code; then ``--rounds`` rounds run the forms interleaved.

Printed per command: each form's median wall time, its ratio to the
default's, and whether its JSON (less its wall-clock fields) is the
default's (``fused``: exactly; ``fast``: the largest difference of any
number).  Ratios are printed, never asserted.  Run:
    python benchmarks/bench_cli_forms.py [--rounds 2]
"""

import argparse
import json
import os
import statistics
import subprocess
import sys
import tempfile
import time

import bench_cli_cache  # this folder is the script's: sys.path[0]

HERE = os.path.dirname(os.path.abspath(__file__))
FAST = os.path.join(HERE, "..", "examples", "configs", "fast.yaml")
COMMANDS = {
    "main job": ["mission", "--failed", "4", "--failure-time", "15", "--json", "--quiet"],
    "simulate 30 s": ["simulate", "--failed", "4", "--failure-time", "0.5", "--goal", "1.5",
                      "-1", "3", "--duration", "30", "--json", "--quiet"],
}
# The mission's wall-clock fields (bench_cli_cache.py's), and simulate's.
WALL_TIME = bench_cli_cache.WALL_TIME | {"wall_time_s", "realtime_factor_achieved"}


def _largest_difference(a, b) -> float:
    """The largest |a - b| over the numbers of two JSON trees (inf where
    their shapes or other values differ)."""
    if isinstance(a, dict) and isinstance(b, dict):
        if a.keys() != b.keys():
            return float("inf")
        return max([_largest_difference(a[k], b[k]) for k in a] + [0.0])
    if isinstance(a, list) and isinstance(b, list):
        if len(a) != len(b):
            return float("inf")
        return max([_largest_difference(x, y) for x, y in zip(a, b)] + [0.0])
    if isinstance(a, (int, float)) and isinstance(b, (int, float)) \
            and not isinstance(a, bool) and not isinstance(b, bool):
        return abs(float(a) - float(b)) if a != b else 0.0
    return 0.0 if a == b else float("inf")


def run_once(argv, cache_dir, config=None):
    env = dict(os.environ, ROTORLOSS_CACHE_DIR=cache_dir)
    env.pop("ROTORLOSS_NO_CACHE", None)
    extra = [] if config is None else ["--config", config]
    t0 = time.perf_counter()
    p = subprocess.run([sys.executable, "-c", bench_cli_cache.RUN, *argv, *extra], env=env,
                       capture_output=True, text=True, check=False)
    wall = time.perf_counter() - t0
    if p.returncode != 0:
        raise SystemExit(f"rotorloss {' '.join(argv + extra)} failed ({p.returncode}): "
                         f"{p.stderr}")
    return wall, bench_cli_cache._timing_free(json.loads(p.stdout), WALL_TIME)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--rounds", type=int, default=2)
    ap.add_argument("--only", choices=sorted(COMMANDS), default=None)
    a = ap.parse_args(argv)
    if a.rounds < 1:
        ap.error(f"--rounds must be at least 1, got {a.rounds}")
    tmp = tempfile.TemporaryDirectory()
    fused = os.path.join(tmp.name, "fused.yaml")
    with open(fused, "w") as f:
        f.write("simulation:\n  fused_controller: true\n")
    forms = {"default": None, "fused": fused, "fast": os.path.abspath(FAST)}
    cache_dir = os.path.join(tmp.name, "cache")
    commands = {k: v for k, v in COMMANDS.items() if a.only in (None, k)}
    walls = {c: {f: [] for f in forms} for c in commands}
    out = {c: {} for c in commands}
    for c, args in commands.items():  # fill the cache and numba's machine code
        for f, path in forms.items():
            out[c][f] = run_once(args, cache_dir, path)[1]
    for _ in range(a.rounds):
        for c, args in commands.items():
            for f, path in forms.items():
                w, js = run_once(args, cache_dir, path)
                walls[c][f].append(w)
                out[c][f] = js
    print(f"median wall of {a.rounds} round(s), warm cache; ratios to the default form")
    for c in commands:
        base = statistics.median(walls[c]["default"])
        line = f"  {c:<14} default {base:6.2f} s"
        for f in ("fused", "fast"):
            w = statistics.median(walls[c][f])
            d = _largest_difference(out[c]["default"], out[c][f])
            line += f"   {f} {w:6.2f} s x{w / base:4.2f} (JSON largest difference {d:.1e})"
        print(line)
    tmp.cleanup()
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
