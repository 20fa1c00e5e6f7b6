"""The certified regions of the position loops (issue 26): per case the
certificate of :func:`rotorloss_drake.roa.position_certify.certify_position`,
``--samples`` states of each set flown in the full closed loop, and a dense
check of ``--dense`` states flown in the polynomial model; the docs' table.

Run: python -m rotorloss_drake.studies.roa_position --samples 100 --dense 1000
     --save docs/studies/roa/position.json [--cases none 4 2,4] [--load FILE] [--table]
"""

from __future__ import annotations

import argparse
import json
import time

import numpy as np

from ..config import Config
from ..failure_cases import FailureCase
from ..plotting.roa_figures import plot_position_slice
from ..roa.flights import is_converged, quadratic_form, sample_in_set, simulate_batch
from ..roa.position import position_loop_model
from ..roa.position_certify import PositionLoopFlights, certify_position

CASES = ((), (4,), (1,), (2,), (3,), (1, 3), (2, 4))


def dense_check(failed, config: Config, S, level: float, duration: float, count: int,
                seed: int = 2026) -> dict:
    """``count`` states uniform in the set flown in the polynomial model
    (RK4, 10 ms steps): how many converge by the rule of the sampled check."""
    model = position_loop_model(failed, config)
    X0 = sample_in_set(S, level, count, np.random.default_rng(seed))
    XT = simulate_batch(model.evaluate, X0, duration, step=0.01)
    VT = quadratic_form(S, np.nan_to_num(XT, nan=1e6))
    ok = is_converged(quadratic_form(S, X0), VT, level)
    return {"states": int(count), "converged": int(np.sum(ok))}


def run(cases, samples: int, dense: int, config: Config | None = None) -> list:
    config = config or Config()
    rows = []
    for failed in cases:
        t0 = time.perf_counter()
        r = certify_position(failed, config, samples=samples, seed=1)
        d = r.to_dict()
        d["wall_s"] = time.perf_counter() - t0
        if dense and r.level > 0:
            d["dense"] = dense_check(failed, config, np.array(r.lyapunov_matrix), r.level,
                                     r.sampled["duration_s"], dense)
        rows.append(d)
    return rows


def table(rows) -> str:
    out = ["| rotors lost | coordinates | V (Q) | rho certified | limited by | "
           "certified delta [m] | hover circle [m] | SOS time [s] | flown / converged | "
           "dense: polynomial model | all converge up to k rho: polynomial / full loop |",
           "|---|---:|---|---:|---|---:|---:|---:|---:|---:|---:|"]
    for d in rows:
        s = d["sampled"]
        lim = d["limited_by"] + (f" ({d['cap']})" if d["limited_by"] == "caps" else "")
        dn = d.get("dense")
        out.append(
            f"| {FailureCase(tuple(d['failed'])).label() or 'none'} | {len(d['coordinates'])} | "
            f"{d['lyapunov_q']} | {d['level']:.3g} | {lim} (SOS {d['level_sos']:.3g}, caps "
            f"{d['level_caps']:.3g} [{d['cap']}], sat. {d['level_saturation']:.3g}) | "
            f"{d['position_radius_m']:.4f} | {d['circle_radius_m']:.4f} | "
            f"{d['solve_time_s']:.0f} ({d['solver']}) | {s['converged']} / {s['flown']} | "
            + (f"{dn['converged']} / {dn['states']} |" if dn else "- |")
            + (f" {d['gap']['largest_polynomial']:g} / {d['gap']['largest_full']:g} |"
               if d.get("gap") else " - |"))
    return "\n".join(out)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--cases", nargs="*", default=None)
    ap.add_argument("--samples", type=int, default=100)
    ap.add_argument("--dense", type=int, default=1000)
    ap.add_argument("--save")
    ap.add_argument("--load")
    ap.add_argument("--table", action="store_true")
    ap.add_argument("--figure", metavar="PNG", help="the (x, y) slice figure of --figure-case")
    ap.add_argument("--figure-case", default="4")
    ap.add_argument("--gap", action="store_true",
                    help="add the gap check (GAP_FACTORS x the level) to each loaded row")
    a = ap.parse_args(argv)
    if a.load:
        rows = json.load(open(a.load))
    else:
        cases = CASES if a.cases is None else [
            () if c == "none" else tuple(int(v) for v in c.split(",")) for c in a.cases]
        rows = run(cases, a.samples, a.dense)
    if a.gap:
        for d in rows:
            d["gap"] = gap(tuple(d["failed"]), Config(), np.array(d["lyapunov_matrix"]),
                           d["level"], d["sampled"]["duration_s"])
    if a.save:
        with open(a.save, "w") as f:
            json.dump(rows, f, indent=1)
    print(table(rows))
    if a.figure:
        c = a.figure_case
        g = figure(() if c == "none" else tuple(int(v) for v in c.split(",")), a.figure,
                   rows=rows)
        print(f"grid: {int(np.sum(g['converged']))} of {g['converged'].size} converged")



def position_grid(failed, config: Config, S, level: float, extent: float, points: int,
                  duration: float) -> dict:
    """The (x, y) slice (other coordinates at the fixed point): a
    ``points`` x ``points`` grid of positions in B within ``extent`` [m] of
    the set-point flown in the full closed loop (converged: the rule of the
    sampled check).  Returns {"x", "y" (axes [m]), "converged" (points x
    points), "S2", "level", "center" (the fixed point's (x, y) in B [m])}."""
    model = position_loop_model(failed, config)
    flights = PositionLoopFlights(model, config)
    i, j = model.coordinates.index("x"), model.coordinates.index("y")
    g = np.linspace(-extent, extent, points)
    ok = np.zeros((points, points), bool)
    for a, yv in enumerate(g):
        for b, xv in enumerate(g):
            x0 = np.zeros(model.size)  # the position at (xv, yv) in B from the set-point
            x0[i], x0[j] = xv - model.x_star[i], yv - model.x_star[j]
            crashed, xe = flights.fly(x0, duration)
            ok[a, b] = (not crashed) and bool(is_converged(float(x0 @ S @ x0),
                                                           float(xe @ S @ xe), level))
    return {"x": g, "y": g, "converged": ok, "S2": np.asarray(S)[np.ix_([i, j], [i, j])],
            "level": level, "center": model.x_star[[i, j]].tolist()}


def figure(failed, path, config: Config | None = None, extent: float = 1.0,
           points: int = 9, rows=None) -> dict:
    """The docs' figure of a case (``rows``: the saved certificates)."""
    config = config or Config()
    d = next(r for r in rows if tuple(r["failed"]) == tuple(failed))
    g = position_grid(failed, config, np.array(d["lyapunov_matrix"]), d["level"], extent,
                      points, d["sampled"]["duration_s"])
    plot_position_slice(g, config.planner.min_delta, path,
                        FailureCase(tuple(failed)).label() or "none")
    return g


GAP_FACTORS = (1.0, 10.0, 100.0, 1e3, 1e4, 1e5)


def gap(failed, config: Config, S, level: float, duration: float, polynomial_states: int = 30,
        full_states: int = 5, seed: int = 11) -> dict:
    """Where the certified level's conservatism lies: for each factor k of
    GAP_FACTORS, states on the boundary V = k rho flown in the polynomial
    model and in the full closed loop; the largest k up to which all of them
    converge, in each ("largest_polynomial", "largest_full"; 0: not even k = 1)."""
    model = position_loop_model(failed, config)
    flights = PositionLoopFlights(model, config)
    rng = np.random.default_rng(seed)
    out = {"factors": list(GAP_FACTORS), "polynomial": [], "full": []}
    for k in GAP_FACTORS:
        lv = k * level
        X0 = sample_in_set(S, lv, polynomial_states, rng, shell=True)
        XT = simulate_batch(model.evaluate, X0, duration, step=0.01)
        VT = quadratic_form(S, np.nan_to_num(XT, nan=1e6))
        out["polynomial"].append(int(np.sum(is_converged(quadratic_form(S, X0), VT, level))))
        ok = 0
        for x in sample_in_set(S, lv, full_states, rng, shell=True):
            crashed, xe = flights.fly(x, duration)
            ok += int((not crashed) and bool(is_converged(float(x @ S @ x), float(xe @ S @ xe),
                                                          level)))
        out["full"].append(ok)
    for name, n in (("polynomial", polynomial_states), ("full", full_states)):
        good = [k for k, c in zip(GAP_FACTORS, out[name]) if c == n]
        first_bad = next((k for k, c in zip(GAP_FACTORS, out[name]) if c < n), None)
        out[f"largest_{name}"] = max([k for k in good if first_bad is None or k < first_bad],
                                     default=0.0)
    out.update(polynomial_states=polynomial_states, full_states=full_states)
    return out


if __name__ == "__main__":
    main()
