"""RRT_FLY with the certified delta against the simulated one (issue 26):
the same seeds on the default field, per failure case, success rate, plan
time and path length, with each steering function's delta and horizon T.

Run: python -m rotorloss_drake.studies.certified_delta --seeds 20
     [--cases 4 2,4 none] [--save FILE.json] [--load FILE.json] [--table]
"""

from __future__ import annotations

import argparse
import copy
import json
import time

import numpy as np

from ..config import Config
from ..failure_cases import FailureCase
from ..planning.planner import plan_case, steer_for
from ..planning.world import load_world


def run(cases, seeds: int, config: Config | None = None) -> list:
    """One row per (case, delta source): the plans over ``seeds`` seeds."""
    base = config or Config()
    world = load_world(None)
    rows = []
    for failed in cases:
        for source in ("simulated", "certified"):
            cfg = copy.deepcopy(base)
            cfg.planner.delta = source
            t0 = time.perf_counter()
            st = steer_for(cfg, failed, world.altitude)
            setup = time.perf_counter() - t0
            cal = st.library.calibration
            plans = []
            for seed in range(seeds):
                cp = plan_case(cfg, world, failed, seed=seed)
                r = cp.result
                plans.append({"seed": seed, "success": bool(r.success),
                              "planning_time_s": float(r.planning_time_s),
                              "path_length_m": float(r.path_length_m) if r.success else None,
                              "edges_simulated": int(r.edges_simulated)})
            rows.append({"failed": list(failed), "delta_source": source,
                         "delta_m": float(st.delta), "horizon_s": float(st.horizon),
                         "certified_ends": int(cal.certified_ends),
                         "library_flights": len(st.library.flights),
                         "setup_s": setup, "plans": plans})
    return rows


def table(rows) -> str:
    """The Markdown table of the docs (docs/planning.md, "The certified delta")."""
    out = ["| rotors lost | delta from | delta [m] | T [s] | library ends in the set | "
           "success | plan time median [s] | p90 [s] | path length median [m] |",
           "|---|---|---:|---:|---:|---:|---:|---:|---:|"]
    for r in rows:
        p = r["plans"]
        t = np.array([x["planning_time_s"] for x in p])
        ok = [x for x in p if x["success"]]
        length = np.median([x["path_length_m"] for x in ok]) if ok else float("nan")
        ends = (f"{r['certified_ends']} / {r['library_flights']}" if r["certified_ends"] >= 0
                else "-")
        out.append(f"| {FailureCase(tuple(r['failed'])).label() or 'none'} | "
                   f"{r['delta_source']} | {r['delta_m']:.4f} | {r['horizon_s']:.2f} | {ends} | "
                   f"{len(ok)} / {len(p)} | {np.median(t):.2f} | {np.percentile(t, 90):.2f} | "
                   f"{length:.2f} |")
    return "\n".join(out)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seeds", type=int, default=20)
    ap.add_argument("--cases", nargs="*", default=["4"])
    ap.add_argument("--save")
    ap.add_argument("--load")
    ap.add_argument("--table", action="store_true")
    a = ap.parse_args(argv)
    if a.load:
        rows = json.load(open(a.load))
    else:
        cases = [() if c == "none" else tuple(int(v) for v in c.split(",")) for c in a.cases]
        rows = run(cases, a.seeds)
    if a.save:
        with open(a.save, "w") as f:
            json.dump(rows, f, indent=1)
    print(table(rows))


if __name__ == "__main__":
    main()
