"""The summary of a campaign's rows: rates with Wilson 95 % intervals, and a table.

``recovery_rate`` is recovered / done, where ``done`` counts every case with
a row, errors included: a case that raised has not shown a recovery.
"""

from ..simulate import ERROR_BAND_M
from .stats import percent as _pct
from .stats import wilson


def _rate(k: int, n: int) -> dict:
    lo, hi = wilson(k, n)
    return {"rate": k / n if n else None, "ci95": [lo, hi]}


def _counts(rows) -> dict:
    n = len(rows)
    out = {"n": n}
    for o in ("recovered", "crashed", "not_settled", "error"):
        out[o if o != "error" else "errors"] = sum(1 for r in rows if r["outcome"] == o)
    out.update(_rate(out["recovered"], n))
    return out


def _set_key(label: str):
    return (len(label.split(",")), label)


# A struck mover's turn this recent [s] (the default planner.mover_horizon)
# is named in the strike's cause: a prediction made before it could still
# be in use.
RECENT_TURN_S = 10.0


def _turn(r: dict) -> str:
    """'; the mover had reversed 1.48 s before' where the struck mover
    turned within RECENT_TURN_S of the strike (rows with
    ``strike_mover_turned_s``), else ''."""
    dt, deg = r.get("strike_mover_turned_s"), r.get("strike_mover_turn_deg")
    if dt is None or deg is None or dt > RECENT_TURN_S:
        return ""
    how = "reversed" if deg >= 150.0 else f"turned {deg:.0f} deg"
    return f"; the mover had {how} {dt:.2f} s before"


def cause(r: dict) -> str:
    """Why a case did not recover, in a few words."""
    def f(v, unit="m"):
        return "-" if v is None else f"{v:.2f} {unit}"
    o = r["outcome"]
    if o == "error":
        return r["error"] or "error"
    if r.get("mission_outcome") is not None:
        if r.get("strike"):
            return (f"struck a {r['strike_with']} at {f(r['strike_time_s'], 's')} "
                    f"(failure {'inside' if r.get('failure_in_exposure') else 'outside'} "
                    f"the route's exposure{_turn(r)})")
        return {"no_path": "no path to the goal after the failure, or not there "
                "by the time limit (held for movers, or flying)"}.get(
            r["mission_outcome"], r["mission_outcome"])
    if o == "crashed":
        return f"ground contact; altitude lost {f(r['altitude_lost_m'])}, swing " \
               f"{f(r['max_excursion_m'])}"
    if r.get("position_control") is False:
        return f"no position control: altitude lost {f(r['altitude_lost_m'])}"
    if r.get("settle_time_s") is None:
        return f"error {f(r['final_error_m'])} at the end (band {ERROR_BAND_M:g} m), " \
               f"swing {f(r['max_excursion_m'])}"
    return f"settled at {f(r['settle_time_s'], 's')} after the failure, too late for the " \
           f"settle window"


def summarise(rows, cases: int, out=None, run: dict | None = None,
              mission: bool = False) -> dict:
    """The summary (the campaign's --json): counts, rates, per rotor set,
    per world (missions), the failing cases, this run's throughput."""
    rows = [r for r in rows if r["case_id"] < cases]
    c = _counts(rows)
    s = {"cases": cases, "done": c["n"], "errors": c["errors"], "recovered": c["recovered"],
         "crashed": c["crashed"], "not_settled": c["not_settled"],
         "recovery_rate": c["rate"], "recovery_ci95": c["ci95"]}
    groups = {}
    for r in rows:
        groups.setdefault(r["failed"], []).append(r)
    s["by_failed"] = {k: _counts(groups[k]) for k in sorted(groups, key=_set_key)}
    if mission:
        s["strikes"] = sum(1 for r in rows if r.get("strike"))
        s["reached_goals"] = sum(1 for r in rows if r.get("goal_reached"))
        worlds = {}
        for r in rows:
            worlds.setdefault(r["world"], []).append(r)
        s["by_world"] = {}
        for w in sorted(worlds, key=str):
            g = worlds[w]
            d = _counts(g)
            d.update({"reached_goals": sum(1 for r in g if r.get("goal_reached")),
                      "strikes": sum(1 for r in g if r.get("strike")),
                      "landed": sum(1 for r in g if r.get("mission_outcome") == "landed"),
                      "no_path": sum(1 for r in g if r.get("mission_outcome") == "no_path")})
            s["by_world"][str(w)] = d
    s["failing"] = [{"case_id": r["case_id"], "failed": r["failed"], "outcome": r["outcome"],
                     "cause": cause(r)} for r in rows if r["outcome"] != "recovered"]
    s["throughput_cases_per_s"] = (run or {}).get("throughput_cases_per_s")
    if run is not None:
        s["run"] = run
    s["out"] = out
    return s


def format_table(s: dict, max_failing: int = 30) -> str:
    """The human form of a summary: a table per rotor set (and world)."""
    lines = [f"{s['done']} of {s['cases']} cases done: {s['recovered']} recovered "
             f"({_pct(s['recovery_rate'])}, 95 % {_pct(s['recovery_ci95'][0])}-"
             f"{_pct(s['recovery_ci95'][1])}), {s['crashed']} crashed, {s['not_settled']} not "
             f"settled, {s['errors']} errors"]
    head = f"{'rotors lost':<12} {'n':>6} {'recovered':>9} {'crashed':>7} {'not_settled':>11} " \
           f"{'errors':>6} {'rate':>8}  95 % interval"
    lines += ["", head, "-" * len(head)]
    for k, g in s["by_failed"].items():
        lines.append(f"{k:<12} {g['n']:>6} {g['recovered']:>9} {g['crashed']:>7} "
                     f"{g['not_settled']:>11} {g['errors']:>6} {_pct(g['rate']):>8}  "
                     f"{_pct(g['ci95'][0])}-{_pct(g['ci95'][1])}")
    if "by_world" in s:
        head = f"{'world':<12} {'n':>6} {'reached':>7} {'landed':>6} {'strikes':>7} " \
               f"{'no_path':>7} {'errors':>6} {'rate':>8}  95 % interval"
        lines += ["", head, "-" * len(head)]
        for w, g in s["by_world"].items():
            lines.append(f"{w:<12} {g['n']:>6} {g['reached_goals']:>7} {g['landed']:>6} "
                         f"{g['strikes']:>7} {g['no_path']:>7} {g['errors']:>6} "
                         f"{_pct(g['rate']):>8}  {_pct(g['ci95'][0])}-{_pct(g['ci95'][1])}")
    if s["failing"]:
        lines += ["", f"failing cases ({len(s['failing'])}):"]
        for f in s["failing"][:max_failing]:
            lines.append(f"  case {f['case_id']:>6}  rotors {f['failed']:<6} {f['outcome']:<12} "
                         f"{f['cause']}")
        if len(s["failing"]) > max_failing:
            lines.append(f"  ... and {len(s['failing']) - max_failing} more (--json lists all)")
    run = s.get("run")
    if run and run.get("ran"):
        lines += ["", f"this run: {run['ran']} cases in {run['elapsed_s']:.1f} s on "
                      f"{run['workers']} worker(s) ({run['backend']}): "
                      f"{run['throughput_cases_per_s']:.3f} cases/s"]
    if s.get("out"):
        lines.append(f"results: {s['out']}")
    for f in s.get("files", []):
        lines.append(f"wrote {f}")
    return "\n".join(lines)
