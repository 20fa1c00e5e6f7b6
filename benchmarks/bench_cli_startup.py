"""What a user waits for on a short ``rotorloss simulate`` (issue 23): the
whole wall clock of the CLI as a fresh process - interpreter start, imports,
designs, the flight, its JSON - against another checkout of the code, run
alternately in this run on the same machine.

Each command runs once first in each checkout (to fill its persistent cache:
the entries are keyed on the code, so each checkout has its own), then
``--rounds`` times alternately; printed: the median wall of each and this
checkout / the reference.  Ratios only, never asserted.  Run:
    git worktree add --detach /tmp/ref <commit>
    python benchmarks/bench_cli_startup.py --reference /tmp/ref [--rounds 5]
"""

import argparse
import os
import statistics
import subprocess
import sys
import time

RUN = "import sys; from rotorloss_drake.cli import main; sys.exit(main(sys.argv[1:]))"
COMMANDS = {
    "simulate, 1 s, healthy": ["simulate", "--goal", "1.5", "-1", "3", "--duration", "1",
                               "--json", "--quiet"],
    "simulate, 1 s, rotor 4 lost": ["simulate", "--failed", "4", "--goal", "1.5", "-1", "3",
                                    "--duration", "1", "--json", "--quiet"],
}


def wall(path: str, argv) -> float:
    env = dict(os.environ, PYTHONPATH=path)
    t0 = time.perf_counter()
    p = subprocess.run([sys.executable, "-c", RUN, *argv], capture_output=True, text=True,
                       env=env, cwd=path)
    if p.returncode != 0:
        raise SystemExit(f"{path}: {' '.join(argv)} failed:\n{p.stderr[-2000:]}")
    return time.perf_counter() - t0


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--reference", required=True, help="a checkout of the code to compare with")
    ap.add_argument("--rounds", type=int, default=5)
    a = ap.parse_args(argv)
    here = os.path.abspath(os.path.join(os.path.dirname(__file__), os.pardir))
    ref = os.path.abspath(a.reference)
    if not os.path.isdir(os.path.join(ref, "rotorloss_drake")):
        raise SystemExit(f"--reference {a.reference}: no rotorloss_drake package there")
    print(f"`rotorloss` as a fresh process, warm caches, median of {a.rounds} rounds; "
          f"reference {ref}")
    for name, cmd in COMMANDS.items():
        wall(here, cmd), wall(ref, cmd)  # fill each checkout's cache
        mine, theirs = [], []
        for _ in range(a.rounds):
            mine.append(wall(here, cmd))
            theirs.append(wall(ref, cmd))
        m, r = statistics.median(mine), statistics.median(theirs)
        print(f"  {name:28s} this checkout {m:5.2f} s   reference {r:5.2f} s   "
              f"ratio {m / r:.2f}")


if __name__ == "__main__":
    main()
