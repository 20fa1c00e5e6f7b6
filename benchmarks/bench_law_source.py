"""The ordinary (single-vehicle) closed loop against another checkout of the
package (issue 23: what writing the laws once on columns costs the N = 1
path). Each round flies, in fresh subprocesses and interleaved, 10 s of
the closed loop (best of 3 runs per process) for two flights: a healthy
step to (4, -3, 3) and rotor 4 lost from its relaxed hover to (1.5, -1, 3).

    git worktree add --detach /tmp/ref 7ca75ba    # the code before the rewrite
    python benchmarks/bench_law_source.py --reference /tmp/ref [--rounds 2]

Printed: each side's real-time factor per flight and round, and the ratio
this checkout / the reference (the median over rounds).  Ratios only: the
machine's other load shows in both sides alike.
"""

import argparse
import os
import statistics
import subprocess
import sys

HERE = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
FLY = r"""
import time
from rotorloss_drake.builders import build_closed_loop
from rotorloss_drake.config import Config
from rotorloss_drake.run import start_simulator
from rotorloss_drake.simulate import start_state
cfg = Config()
failed = {failed!r}
d, h = build_closed_loop(cfg, initial_failed=failed, goal={goal!r}, log="state")
x0 = start_state(cfg, (0.0, 0.0, 3.0), failed)
best = 1e9
for _ in range(3):
    sim, ctx = start_simulator(cfg, d, h, x0)
    t0 = time.perf_counter()
    sim.AdvanceTo(10.0)
    best = min(best, time.perf_counter() - t0)
print(10.0 / best)
"""
FLIGHTS = (("healthy", (), (4.0, -3.0, 3.0)), ("rotor 4 lost", (4,), (1.5, -1.0, 3.0)))


def rtf(root: str, failed, goal) -> float:
    env = dict(os.environ, PYTHONPATH=root)
    p = subprocess.run([sys.executable, "-c", FLY.format(failed=failed, goal=goal)], cwd=root,
                       env=env, capture_output=True, text=True, check=False)
    if p.returncode != 0:
        raise SystemExit(f"the flight in {root} failed: {p.stderr}")
    return float(p.stdout.strip().splitlines()[-1])


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--reference", required=True, help="a checkout of the code to compare with")
    ap.add_argument("--rounds", type=int, default=2)
    a = ap.parse_args()
    ref = os.path.abspath(a.reference)
    if not os.path.isdir(os.path.join(ref, "rotorloss_drake")):
        raise SystemExit(f"--reference {a.reference}: no rotorloss_drake package there")
    for name, failed, goal in FLIGHTS:
        ratios = []
        for r in range(a.rounds):
            old, new = rtf(ref, failed, goal), rtf(HERE, failed, goal)
            ratios.append(new / old)
            print(f"  {name:13s} round {r + 1}: reference RTF {old:5.1f}, this checkout "
                  f"RTF {new:5.1f}")
        print(f"{name}: this checkout / reference = {statistics.median(ratios):.2f} "
              f"(median of {a.rounds})")


if __name__ == "__main__":
    main()
