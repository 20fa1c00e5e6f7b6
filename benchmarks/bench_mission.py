"""Where a mission's wall time goes (issues 21 and 23): one case of a
campaign spec, flown as ``rotorloss campaign SPEC --case ID`` flies it, with
every ``Simulator.AdvanceTo`` of the run attributed to what asked for it.

Printed, per kind of flight: calls, simulated seconds, wall seconds, its
real-time factor and its share of the case's wall time; then the wall time
spent outside any simulation (planning, collision and mover checks, diagram
building) and the whole case.  The kinds:

- ``mission flight``: the flight itself (``ChunkedFlight.advance_to``);
- ``candidate previews``: the flown candidates - holds, evasions, resumes,
  the transition's hold points (``ChunkedFlight.preview``);
- ``planner FLYs``: RRT_FLY's steering flights, calibrations included
  (``planning.flyer``, ``planning.steer``);
- ``route flown once``: the healthy route flown without failures for its
  exposure and its time (``planning.execute.execute``);
- ``swing library``: its flights (``envelope``);
- ``other``: any other simulation.

The persistent cache is used as the CLI uses it: run twice and read the
second (warm) run, or pass ``--no-cache`` to see the cold cost.  Ratios and
shares are printed, never asserted.  Run:
    python benchmarks/bench_mission.py [--spec examples/campaigns/movers.yaml] [--case 83]
        [--detector residual --noise default]
"""

import argparse
import collections
import sys
import time

from pydrake.systems.analysis import Simulator

KINDS = [  # (kind, module path part, function name); the innermost match wins
    ("candidate previews", "planning/execute.py", "preview"),
    ("mission flight", "planning/execute.py", "advance_to"),
    ("route flown once", "planning/execute.py", "execute"),
    ("planner FLYs", "planning/flyer.py", None),
    ("planner FLYs", "planning/steer.py", None),
    ("swing library", "envelope.py", None),
]


def _kind() -> str:
    f = sys._getframe(2)
    while f is not None:
        path = f.f_code.co_filename.replace("\\", "/")
        for kind, part, name in KINDS:
            if path.endswith(part) and (name is None or f.f_code.co_name == name):
                return kind
        f = f.f_back
    return "other"


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--spec", default="examples/campaigns/movers.yaml")
    ap.add_argument("--case", type=int, default=83)
    ap.add_argument("--no-cache", action="store_true")
    ap.add_argument("--detector", choices=("oracle", "residual"), default=None,
                    help="passed to the campaign command (default: the spec's)")
    ap.add_argument("--noise", default=None, help="passed to the campaign command")
    a = ap.parse_args(argv)

    stats = collections.defaultdict(lambda: [0, 0.0, 0.0])  # calls, simulated s, wall s
    original = Simulator.AdvanceTo

    def timed(sim, t):
        kind = _kind()
        t0, w0 = sim.get_context().get_time(), time.perf_counter()
        try:
            return original(sim, t)
        finally:
            s = stats[kind]
            s[0] += 1
            s[1] += sim.get_context().get_time() - t0
            s[2] += time.perf_counter() - w0

    Simulator.AdvanceTo = timed
    from rotorloss_drake.cli import main as cli
    args = ["campaign", a.spec, "--case", str(a.case), "--json", "--quiet"]
    if a.no_cache:
        args.append("--no-cache")
    for flag, value in (("--detector", a.detector), ("--noise", a.noise)):
        if value is not None:
            args += [flag, value]
    w0 = time.perf_counter()
    import contextlib
    import io
    out = io.StringIO()
    with contextlib.redirect_stdout(out):
        rc = cli(args)
    wall = time.perf_counter() - w0
    Simulator.AdvanceTo = original
    print(f"case {a.case} of {a.spec}: exit {rc}, wall {wall:.1f} s (imports excluded)")
    print(f"{'kind':<20} {'calls':>6} {'sim [s]':>9} {'wall [s]':>9} {'RTF':>6} {'share':>6}")
    sim_wall = 0.0
    for kind in sorted(stats, key=lambda k: -stats[k][2]):
        n, s, w = stats[kind]
        sim_wall += w
        print(f"{kind:<20} {n:>6d} {s:>9.1f} {w:>9.1f} {s / max(w, 1e-9):>6.1f} "
              f"{100 * w / wall:>5.1f}%")
    print(f"{'outside simulation':<20} {'':>6} {'':>9} {wall - sim_wall:>9.1f} {'':>6} "
          f"{100 * (wall - sim_wall) / wall:>5.1f}%")
    total_sim = sum(s[1] for s in stats.values())
    print(f"simulated {total_sim:.1f} s in all: {total_sim / wall:.1f} simulated seconds "
          f"per wall second of the case")
    return 0


if __name__ == "__main__":
    sys.exit(main())
