"""How a long-running process grows (session 18: two campaign workers reached
11-13 GB each after about 80 mover missions and thrashed).

Printed, as the resident set size (RSS, from /proc) gained per repetition
after a warm-up, with Python's garbage collector run each time:

- ``start_state`` with rotor 4 lost (the relaxed hover every flight of a
  mission starts from; ``equilibrium.solve_equilibrium`` behind it), and
  the same with the equilibrium cache emptied before each call (the code
  before session 18 solved it at every call);
- one closed-loop diagram built, started and flown 0.2 s, then dropped
  (pydrake 1.51 never frees a Python LeafSystem that holds its own port
  objects, drake#22515, and every system here does); and the same flown
  by ``run.advance`` (which clears its monitor) and let go by
  ``run.release``, as the flights do since session 19;
- with ``--cases ID ...``: each campaign case of ``--spec`` flown in turn in
  this process, as a serial campaign worker does (the first also fills the
  process's caches of designs, calibrations and libraries).

``--uncached-equilibria`` flies the cases as the code before that cache
did.  Nothing is asserted.  Run:
    python benchmarks/bench_memory.py [--repeats 20] [--cases 0 1 2] [--uncached-equilibria]
"""

import argparse
import contextlib
import gc
import io
import os
import time

from rotorloss_drake import equilibrium
from rotorloss_drake.builders import build_closed_loop
from rotorloss_drake.config import Config
from rotorloss_drake.run import advance, release, start_simulator
from rotorloss_drake.simulate import start_state


def rss_mb() -> float:
    with open(f"/proc/{os.getpid()}/statm") as f:
        return int(f.read().split()[1]) * os.sysconf("SC_PAGE_SIZE") / 1e6


def per_repeat(fn, repeats: int) -> float:
    fn()
    gc.collect()
    r0 = rss_mb()
    for _ in range(repeats):
        fn()
        gc.collect()
    return (rss_mb() - r0) / repeats


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeats", type=int, default=20)
    ap.add_argument("--spec", default="examples/campaigns/movers.yaml")
    ap.add_argument("--cases", nargs="*", default=[])
    ap.add_argument("--uncached-equilibria", action="store_true",
                    help="solve every relaxed hover afresh, as before session 18")
    a = ap.parse_args(argv)
    if a.repeats < 1:
        ap.error(f"--repeats must be at least 1, got {a.repeats}")
    cfg = Config()

    def hover():
        start_state(cfg, (0.0, 0.0, 3.0), (4,))

    def diagram():
        d, h = build_closed_loop(cfg, initial_failed=(4,), goal=(1.5, -1.0, 3.0), log="state")
        sim, _ = start_simulator(cfg, d, h, start_state(cfg, (0.0, 0.0, 3.0), (4,)))
        sim.Initialize()
        sim.AdvanceTo(0.2)

    def diagram_released():  # as the flights do since session 19
        d, h = build_closed_loop(cfg, initial_failed=(4,), goal=(1.5, -1.0, 3.0), log="state")
        sim, _ = start_simulator(cfg, d, h, start_state(cfg, (0.0, 0.0, 3.0), (4,)))
        advance(sim, h, 0.2)
        release(d)

    def hover_uncached():  # as every start_state was before session 18's cache
        equilibrium._EQUILIBRIA.clear()
        hover()

    print(f"start_state, rotor 4 lost:              {per_repeat(hover, a.repeats):7.3f} MB each")
    print(f"... the equilibrium cache emptied each: {per_repeat(hover_uncached, a.repeats):7.3f} "
          "MB each")
    print(f"closed-loop diagram, built and flown:   {per_repeat(diagram, a.repeats):7.3f} MB each")
    print(f"... flown by run.advance, run.release:  {per_repeat(diagram_released, a.repeats):7.3f} "
          "MB each")
    if a.cases:
        from rotorloss_drake.cli import main as cli
        if a.uncached_equilibria:
            equilibrium._EQUILIBRIA.get = lambda key, make: make()
        for case in a.cases:
            r0, t0 = rss_mb(), time.perf_counter()
            with contextlib.redirect_stdout(io.StringIO()):
                try:
                    cli(["campaign", a.spec, "--case", str(case), "--json"])
                except SystemExit:
                    pass
            gc.collect()
            print(f"campaign case {case}: +{rss_mb() - r0:6.0f} MB in "
                  f"{time.perf_counter() - t0:5.0f} s (RSS {rss_mb():.0f} MB)")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
