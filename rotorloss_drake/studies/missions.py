"""The random-mission study: missions that lose rotors at random times along
the whole route, on several pillar fields, run on a local process pool.

    python -m rotorloss_drake.studies.missions --single 100 --staged 100 --out docs/studies/missions

Each case derives from (study seed, case id) alone, so any row can be rerun
alone; every strike is listed with the ``rotorloss mission`` command line
that reproduces it.  Writes ``cases.jsonl`` (one row per case) and
``summary.json`` / ``summary.md`` (rates with Wilson 95 % intervals).
"""

import argparse
import concurrent.futures as cf
import json
import os
import time

import numpy as np

from ..campaign.stats import wilson
from ..config import Config
from ..failure import RotorFailure
from ..mission import run_mission
from ..mission.route import prepare_route
from ..planning.world import WORLDS_DIR, load_world
from ..plotting.envelope_figures import write_envelope_figure

FIELDS = ("default", "field_a", "field_b")


def _world_path(field: str) -> str:
    return os.path.join(WORLDS_DIR, f"{field}.yaml")


def case_spec(seed: int, case_id: int, kind: str, fields=FIELDS) -> dict:
    """The parameters of one case, from (seed, case id, kind) alone.  The
    failure times are fractions of the route time (known once it is flown)."""
    rng = np.random.default_rng([seed, case_id, 0 if kind == "single" else 1])
    if kind == "single":
        return {"case_id": case_id, "kind": kind, "field": fields[case_id % len(fields)],
                "route_seed": int(rng.integers(0, 1000)), "rotors": [[int(rng.integers(1, 5))]],
                "fractions": [float(rng.uniform(0.0, 1.0))]}
    pair = [[2, 4], [1, 3]][int(rng.integers(0, 2))]
    third = [r for r in (1, 2, 3, 4) if r not in pair][int(rng.integers(0, 2))]
    f1 = float(rng.uniform(0.0, 0.8))
    return {"case_id": case_id, "kind": kind, "field": "default",
            "route_seed": int(rng.integers(0, 1000)), "rotors": [pair, [third]],
            "fractions": [f1, float(rng.uniform(0.0, 1.0))]}


_ROUTES = {}

# Named lever sets: "all" is the default configuration; "none" turns every
# mission-safety lever off (the behaviour before them); "no_X" all but X.
LEVERS = ("cruise_speed", "track_yaw", "failure_aware_route", "hold_from_walls",
          "stiff_nominal", "route_candidates", "land_guidance")


def lever_config(levers: str):
    import dataclasses as dc

    cfg = Config()
    off = set(LEVERS) if levers == "none" else (
        {levers[3:]} if levers.startswith("no_") else set())
    if levers not in ("all", "none") and not (levers.startswith("no_") and levers[3:] in LEVERS):
        raise ValueError(f"--levers {levers!r}: allowed all, none, or no_ + one of {LEVERS}")
    flags = ("track_yaw", "failure_aware_route", "hold_from_walls")
    cfg.planner = dc.replace(cfg.planner, **{k: False for k in off if k in flags})
    if "cruise_speed" in off:
        cfg.controller.position.cruise_speed = float("inf")
    if "stiff_nominal" in off:  # the four-rotor weights flown before (Q on n: 100)
        cfg.controller.nominal.Q[0:2] = [100.0, 100.0]
    if "route_candidates" in off:
        cfg.planner.route_candidates = 1
    if "land_guidance" in off:
        cfg.controller.position.land_accel_xy = 0.0
    return cfg


def run_case(spec: dict) -> dict:
    """Fly one case (in a worker process); returns its row."""

    t0 = time.perf_counter()
    row = dict(spec)
    try:
        cfg = lever_config(spec["levers"])
        world = load_world(_world_path(spec["field"]))
        key = (spec["levers"], spec["field"], spec["route_seed"])
        if key not in _ROUTES:
            _ROUTES[key] = prepare_route(cfg, world, spec["route_seed"])
        rp = _ROUTES[key]
        T = rp.info["route_time_s"]
        t1 = 2.0 + spec["fractions"][0] * max(T - 2.0, 0.0)
        times = [round(t1, 2)]
        if spec["kind"] == "staged":
            # The third loss after the replan has begun (two lost: 10 s settle).
            times.append(round(t1 + 10.0 + spec["fractions"][1] * 20.0, 2))
        failures = [RotorFailure(list(r), t) for r, t in zip(spec["rotors"], times)]
        r = run_mission(cfg, world, failures, seed=spec["route_seed"], route=rp)
        i = r.info
        row.update({
            "failure_times": times, "outcome": r.outcome, "success": r.success,
            "strike_time_s": i.get("strike_time_s"), "strike_with": i.get("strike_with"),
            "failure_in_exposure": i.get("failure_in_exposure"),
            "exposure": i.get("exposure"), "route_time_s": T,
            "route_margin_m": i.get("route_margin_m"),
            "transition_excursion_m": i.get("transition_excursion_m"),
            "predicted_clearance_m": i.get("predicted_clearance_m"),
            "transition_min_clearance_m": i.get("transition_min_clearance_m"),
            "min_clearance_m": r.min_clearance_m,
            "touchdown_speed_m_s": i.get("touchdown_speed_m_s"), "error": None,
        })
    except Exception as e:  # a case that raises is a finding, not a stop
        row.update({"outcome": "error", "success": False, "error": f"{type(e).__name__}: {e}"})
    row["command"] = command_line(row)
    row["wall_s"] = time.perf_counter() - t0
    return row


def command_line(row: dict) -> str:
    parts = ["rotorloss mission"]
    for r, t in zip(row["rotors"], row.get("failure_times", [])):
        parts += [f"--failed {','.join(map(str, r))}", f"--failure-time {t}"]
    parts.append(f"--seed {row['route_seed']}")
    if row["field"] != "default":
        parts.append(f"--world rotorloss_drake/worlds/{row['field']}.yaml")
    return " ".join(parts)


def summarise(rows) -> dict:
    out = {"cases": len(rows), "groups": {}}
    groups = {}
    for r in rows:
        groups.setdefault(f"{r['kind']} {r['field']}", []).append(r)
        groups.setdefault(f"{r['kind']} all", []).append(r)
    for g, rs in sorted(groups.items()):
        n = len(rs)
        ok = sum(1 for r in rs if r["success"])
        strikes = [r for r in rs if r.get("strike_time_s") is not None
                   or (r["outcome"] == "crashed")]
        unpredicted = [r for r in strikes if not r.get("failure_in_exposure")]
        exp = [r["exposure"] for r in rs if r.get("exposure") is not None]
        lo, hi = wilson(ok, n)
        out["groups"][g] = {
            "n": n, "success": ok, "rate": ok / n if n else None, "ci95": [lo, hi],
            "crashed": len(strikes), "unpredicted_strikes": len(unpredicted),
            "no_path": sum(1 for r in rs if r["outcome"] == "no_path"),
            "errors": sum(1 for r in rs if r["outcome"] == "error"),
            "mean_route_exposure": float(np.mean(exp)) if exp else None,
        }
    err = [r["transition_min_clearance_m"] - r["predicted_clearance_m"] for r in rows
           if r.get("predicted_clearance_m") is not None
           and r.get("transition_min_clearance_m") is not None]
    if err:
        e = np.array(err)
        out["prediction_error_m"] = {
            "n": len(e), "median": float(np.median(e)), "p05": float(np.percentile(e, 5)),
            "p01": float(np.percentile(e, 1)), "min": float(np.min(e)),
            "note": "flown minus predicted clearance in the 3 s after the first loss "
                    "(negative: the loss came closer than predicted)"}
    out["failures"] = [{k: r.get(k) for k in ("case_id", "kind", "field", "outcome",
                                               "strike_with", "strike_time_s",
                                               "failure_in_exposure", "error", "command")}
                       for r in rows if not r["success"]]
    return out


def to_markdown(s: dict) -> str:
    lines = ["| group | n | success | rate | 95 % interval | crashed | unpredicted | no_path |"
             " errors | mean exposure |", "|---|---|---|---|---|---|---|---|---|---|"]
    for g, v in s["groups"].items():
        me = "-" if v["mean_route_exposure"] is None else f"{v['mean_route_exposure']:.2f}"
        lines.append(f"| {g} | {v['n']} | {v['success']} | {v['rate']:.3f} | "
                     f"{v['ci95'][0]:.3f}-{v['ci95'][1]:.3f} | {v['crashed']} | "
                     f"{v['unpredicted_strikes']} | {v['no_path']} | {v['errors']} | {me} |")
    pe = s.get("prediction_error_m")
    if pe:
        lines += ["", f"Exposure predictor, flown minus predicted clearance after the loss over "
                  f"{pe['n']} cases: median {pe['median']:+.3f} m, 5th percentile "
                  f"{pe['p05']:+.3f} m, 1st {pe['p01']:+.3f} m, worst {pe['min']:+.3f} m."]
    lines += ["", "Every case that did not reach the goal (or land):", ""]
    for f in s["failures"]:
        why = f["error"] or (f"{f['outcome']}, {f['strike_with'] or '-'} at "
                             f"{f['strike_time_s'] if f['strike_time_s'] is not None else '-'} s, "
                             f"failure {'inside' if f['failure_in_exposure'] else 'outside'} "
                             "the route's reported exposure")
        lines.append(f"- case {f['case_id']} ({f['kind']}, {f['field']}): {why} - "
                     f"`{f['command']}`")
    return "\n".join(lines) + "\n"


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--single", type=int, default=300, help="single-rotor missions")
    ap.add_argument("--staged", type=int, default=100, help="staged three-rotor missions")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--levers", default="all", help="all, none, or no_<lever>")
    ap.add_argument("--out", help="output directory of the study")
    ap.add_argument("--figure", metavar="PNG",
                    help="only write the transition-envelope figure (default field, seed 0)")
    a = ap.parse_args(argv)
    try:
        lever_config(a.levers)
    except ValueError as e:
        ap.error(str(e))
    for name in ("single", "staged", "seed"):
        if getattr(a, name) < 0:
            ap.error(f"--{name} {getattr(a, name)}: must be >= 0")
    if a.workers < 1:
        ap.error(f"--workers {a.workers}: must be >= 1")
    if a.figure:
        path, e = write_envelope_figure(a.figure, lever_config(a.levers))
        print(f"wrote {path} (route exposure {e:.3f})")
        return
    if not a.out:
        ap.error("--out is required (or --figure)")
    os.makedirs(a.out, exist_ok=True)
    specs = [case_spec(a.seed, i, "single") for i in range(a.single)]
    specs += [case_spec(a.seed, a.single + i, "staged") for i in range(a.staged)]
    for sp in specs:
        sp["levers"] = a.levers
    # Single and staged cases alternate, so a run stopped early is balanced
    # over fields and kinds.
    single = [s for s in specs if s["kind"] == "single"]
    staged = [s for s in specs if s["kind"] == "staged"]
    specs = [s for pair in zip(single, staged) for s in pair]
    specs += single[len(staged):] + staged[len(single):]
    t0 = time.perf_counter()
    rows = []
    path = os.path.join(a.out, "cases.jsonl")
    # Resume: rows already written (same levers) are kept and not rerun.
    for p in (path, path + ".part"):
        if os.path.exists(p):
            with open(p) as f:
                rows = [json.loads(line) for line in f if line.strip()]
            break
    rows = [r for r in rows if r.get("levers") == a.levers and r["outcome"] != "error"]
    done = {r["case_id"] for r in rows}
    specs = [s for s in specs if s["case_id"] not in done]
    with cf.ProcessPoolExecutor(a.workers) as ex, open(path + ".part", "w") as f:
        for row in rows:
            f.write(json.dumps(row) + "\n")
        for row in ex.map(run_case, specs, chunksize=4):
            rows.append(row)
            f.write(json.dumps(row) + "\n")
            f.flush()
            print(f"{len(rows)}/{len(specs) + len(done)} case {row['case_id']} {row['outcome']} "
                  f"({row['wall_s']:.1f} s)", flush=True)
    os.replace(path + ".part", path)
    s = summarise(sorted(rows, key=lambda r: r["case_id"]))
    s["levers"] = a.levers
    s["wall_time_s"] = time.perf_counter() - t0
    s["workers"] = a.workers
    s["machine"] = f"{os.cpu_count()} cores"
    with open(os.path.join(a.out, "summary.json"), "w") as f:
        json.dump(s, f, indent=1)
    with open(os.path.join(a.out, "summary.md"), "w") as f:
        f.write(to_markdown(s))
    print(to_markdown(s))


if __name__ == "__main__":
    main()
