"""The README's main job, as a user runs it, with and without the persistent
cache (issue 23): ``rotorloss mission --failed 4 --failure-time 15 --json``,
each run a fresh subprocess timed by its wall clock (interpreter start-up and
imports included).

Per round, in this order:

- ``--no-cache``: every design, FLY calibration and swing library computed,
  nothing read or written (the code before the cache did the same work);
- cold: an empty cache folder (``ROTORLOSS_CACHE_DIR``), filled by the run;
- warm: the same folder again, every entry read.

Printed: the median wall time of each, the ratios warm / cold,
warm / no-cache and cold / no-cache, and whether the three runs' JSON
(less its wall-clock fields) is the same.  Ratios are printed, never
asserted.  With ``--reference DIR`` (a checkout of other code), each round
runs the reference's three too, right after this checkout's, and the
ratios this / reference are printed per mode.  Run (the machine's other load
shows in the times: compare the ratios of one run):
    python benchmarks/bench_cli_cache.py [--rounds 1] [--reference /tmp/ref]
"""

import argparse
import json
import os
import statistics
import subprocess
import sys
import tempfile
import time

ARGV = ["mission", "--failed", "4", "--failure-time", "15", "--json", "--quiet"]
# Wall-clock fields of the mission's JSON (the rest is simulated time and state).
WALL_TIME = {"replan_time_s", "calibration_time_s", "planning_time_s"}
RUN = "import sys; from rotorloss_drake.cli import main; sys.exit(main(sys.argv[1:]))"


def _timing_free(d, drop=WALL_TIME):
    """``d`` (a JSON tree) without its ``drop`` keys, at every depth."""
    if isinstance(d, dict):
        return {k: _timing_free(v, drop) for k, v in d.items() if k not in drop}
    if isinstance(d, list):
        return [_timing_free(v, drop) for v in d]
    return d


def run_once(cache_dir, extra=(), code=None):
    env = dict(os.environ, ROTORLOSS_CACHE_DIR=cache_dir)
    env.pop("ROTORLOSS_NO_CACHE", None)
    if code is not None:
        env["PYTHONPATH"] = code
    t0 = time.perf_counter()
    p = subprocess.run([sys.executable, "-c", RUN, *ARGV, *extra], env=env,
                       capture_output=True, text=True, check=False)
    wall = time.perf_counter() - t0
    if p.returncode != 0:
        raise SystemExit(f"rotorloss {' '.join(ARGV)} failed ({p.returncode}): {p.stderr}")
    return wall, json.loads(p.stdout)


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--rounds", type=int, default=1)
    ap.add_argument("--reference", help="a checkout of other code, run alike in each round")
    a = ap.parse_args()
    here = os.path.abspath(os.path.join(os.path.dirname(__file__), os.pardir))
    codes = {"this": here}
    if a.reference:
        ref = os.path.abspath(a.reference)
        if not os.path.isdir(os.path.join(ref, "rotorloss_drake")):
            raise SystemExit(f"--reference {a.reference}: no rotorloss_drake package there")
        codes["reference"] = ref
    times = {(c, m): [] for c in codes for m in ("no-cache", "cold", "warm")}
    outcomes = []
    for r in range(a.rounds):
        for c, code in codes.items():
            with tempfile.TemporaryDirectory(prefix="rotorloss-bench-cache-") as d:
                for mode, extra in (("no-cache", ["--no-cache"]), ("cold", []), ("warm", [])):
                    wall, out = run_once(d, extra, code)
                    times[c, mode].append(wall)
                    if c == "this":
                        outcomes.append(_timing_free(out))
                    print(f"round {r + 1} {c:9s} {mode:8s} {wall:7.2f} s  "
                          f"outcome {out['outcome']}", flush=True)
    if a.reference:
        print(f"\nthis checkout / reference ({codes['reference']}), median wall time:")
        for mode in ("no-cache", "cold", "warm"):
            m = statistics.median(times["this", mode])
            f = statistics.median(times["reference", mode])
            print(f"  {mode:8s} {m:7.2f} s / {f:7.2f} s = {m / f:.2f}")
    med = {k: statistics.median(times["this", k]) for k in ("no-cache", "cold", "warm")}
    print(f"\n`rotorloss {' '.join(ARGV)}`, {a.rounds} round(s), median wall time:")
    for k in ("no-cache", "cold", "warm"):
        print(f"  {k:8s} {med[k]:7.2f} s")
    print(f"  warm / cold      {med['warm'] / med['cold']:.2f}")
    print(f"  warm / no-cache  {med['warm'] / med['no-cache']:.2f}")
    print(f"  cold / no-cache  {med['cold'] / med['no-cache']:.2f}")
    same = all(o == outcomes[0] for o in outcomes)
    print(f"  same JSON (less wall-clock fields) in all {len(outcomes)} runs: {same}")


if __name__ == "__main__":
    main()
