"""The docs' certified-region study (docs/planning.md, "Certified regions of
attraction"): every case certified, its Markdown table and the slice
figure.

Run ``python -m rotorloss_drake.studies.roa --table --figure PNG [--save JSON]``.
"""

import json
import os
import sys
from typing import Sequence

from ..config import load_config
from ..failure_cases import FailureCase
from ..plotting.roa_figures import plot_roa_slices
from ..roa import (
    CASES,
    DEFAULT_SAMPLES,
    SOLVERS,
    RoaResult,
    certify,
    closed_loop_model,
    converged_batch,
    flight_duration,
    sample_in_set,
    slice_data,
)


def table(results: Sequence[RoaResult]) -> str:
    """The docs' Markdown table of certified and simulated levels."""
    rows = ["| rotors lost | coordinates | V from | rho certified | limited by | "
            "ball radius | volume radius | solver time [s] | flown / converged | "
            "rho simulated, polynomial | rho simulated, reduced loop |",
            "|---|---|---|---|---|---|---|---|---|---|---|"]
    f = lambda v: "-" if v is None else f"{v:.3g}"  # noqa: E731

    def sim(v, r):  # a level at the chart limit is a lower bound
        return f(v) if v is None or not r.simulated_at_chart_limit else f"{f(v)} (limit)"
    for r in results:
        lyap = r.lyapunov_source + (f" (blend {r.lyapunov_blend:g})" if r.lyapunov_blend else "")
        rows.append(
            f"| {FailureCase(tuple(r.failed)).label()} | {', '.join(r.coordinates)} | {lyap} | "
            f"{f(r.level)} | {r.limited_by} (SOS {f(r.level_sos)}, sat. "
            f"{f(r.level_saturation)}) | {f(r.ball_radius)} | {f(r.volume_radius)} | "
            f"{r.solve_time_s:.2f} ({r.solver}, deg {r.multiplier_degree}) | "
            f"{r.sampled['flown']} / {r.sampled['converged']} | "
            f"{sim(r.level_simulated_polynomial, r)} | {sim(r.level_simulated_reduced, r)} |")
    return "\n".join(rows)


def dense_check(results: Sequence[RoaResult], config, count: int = 1000,
                seed: int = 2026) -> str:
    """The docs' dense check: ``count`` states uniform in each certified set
    V <= rho, flown in the polynomial model and in the true reduced loop
    (sqrt, saturating mixer; batched RK4) for the case's flight duration.
    Returns the Markdown table (converged of ``count``, per model)."""
    import numpy as np

    rows = ["| rotors lost | states | converged, polynomial model | converged, reduced loop |",
            "|---|---:|---:|---:|"]
    for r in results:
        model = closed_loop_model(tuple(r.failed), config, r.order)
        S = np.array(r.lyapunov_matrix)
        X0 = sample_in_set(S, r.level, count, np.random.default_rng(seed))
        T = flight_duration(model)
        ok_p = int(np.sum(converged_batch(model, S, X0, T, True, r.level)))
        ok_t = int(np.sum(converged_batch(model, S, X0, T, False, r.level)))
        rows.append(f"| {FailureCase(tuple(r.failed)).label()} | {count} | {ok_p} | {ok_t} |")
    return "\n".join(rows)


def main(argv=None) -> int:
    """``python -m rotorloss_drake.studies.roa --table [--figure PNG] [--samples N]``:
    certify every case, print the docs' table (and write the figure)."""
    import argparse
    ap = argparse.ArgumentParser(prog="python -m rotorloss_drake.studies.roa")
    ap.add_argument("--table", action="store_true", help="print the Markdown table")
    ap.add_argument("--figure", default=None, help="write the slice figure (PNG) here")
    ap.add_argument("--samples", type=int, default=DEFAULT_SAMPLES,
                    help="states flown inside each set in the full closed loop")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--solver", default="Clarabel", choices=SOLVERS)
    ap.add_argument("--cases", default=None,
                    help="only these cases, ';'-separated lost-rotor lists ('none' = four "
                         "rotors), e.g. '2,4;2,3,4' (default: all of CASES)")
    ap.add_argument("--save", default=None, help="write the results (JSON) here")
    ap.add_argument("--dense", type=int, default=0, metavar="N",
                    help="also print the dense check: N states in each certified set flown "
                         "in the polynomial model and the true reduced loop")
    ap.add_argument("--load", default=None,
                    help="read results written by --save; compute only the cases missing")
    args = ap.parse_args(argv)
    config = load_config(None)
    results = []
    if args.load:
        with open(args.load) as fh:
            results = [RoaResult(**d) for d in json.load(fh)]
    have = {tuple(r.failed) for r in results}
    wanted = CASES if args.cases is None else [
        FailureCase.of("" if c.strip() == "none" else c).failed for c in args.cases.split(";")]
    for failed in (c for c in wanted if c not in have):
        r = certify(failed, config, solver=args.solver, samples=args.samples, seed=args.seed,
                    simulated=True)
        results.append(r)
        print(f"rotors {FailureCase(failed).label()}: rho {r.level:.4g} "
              f"({r.solve_time_s:.2f} s), {r.sampled['converged']}/{r.sampled['flown']} "
              "converged", file=sys.stderr, flush=True)
        if args.save:  # after every case: an interrupted run keeps what it did
            tmp = args.save + ".tmp"
            with open(tmp, "w") as fh:
                json.dump([x.to_dict() for x in results], fh)
            os.replace(tmp, args.save)
    order = {c: i for i, c in enumerate(CASES)}
    results.sort(key=lambda r: order.get(tuple(r.failed), len(order)))
    if args.table:
        print(table(results))
    if args.dense:
        print(dense_check(results, config, args.dense))
    if args.figure:
        plot_roa_slices([slice_data(r, config) for r in results], args.figure)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
