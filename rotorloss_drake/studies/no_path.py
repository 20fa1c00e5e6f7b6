"""Why mover missions end ``no_path`` (issue 21): each case flown again,
its mission report read for how it ended - the rotor-loss replan found no
path and the vehicle held until the time limit, it was held for movers
until ``planner.max_blocked_time`` was used up, or the time limit came while
it flew its plan - with its obstacle replans (and whether it reached the
cap ``planner.max_obstacle_replans``), its time held and its distance to
the goal at the end::

    python -m rotorloss_drake.studies.no_path examples/campaigns/movers.yaml \\
        --cases 2,3,10 --out docs/studies/moving_s30_nopath.jsonl [--config FILE]
    python -m rotorloss_drake.studies.no_path --table docs/studies/moving_s30_nopath*.jsonl

One JSON line per case is appended to ``--out`` as it is flown (a rerun
skips the cases already there); ``--table`` prints the markdown table and
the count of each ending that docs/planning.md quotes.
"""

import argparse
import collections
import json
import os

from ..campaign.load import load_campaign, parse_ids
from ..config import load_config
from .mover_case import fly

ENDINGS = {
    "replan": "the rotor-loss replan found no path; held until the time limit",
    "blocked": "held for movers until planner.max_blocked_time was used up",
    "flying": "the time limit came while it flew its plan",
}


def ending(info: dict) -> str:
    """The key of :data:`ENDINGS` for a ``no_path`` mission's report (or
    the report's note itself when it is none of them)."""
    note = info.get("note") or ""
    if not note:
        return "replan"
    if note.startswith("held for movers"):
        return "blocked"
    if note.startswith("the time limit came"):
        return "flying"
    return note


def record(spec: str, case_id: int, config=None) -> dict:
    row, info = fly(spec, case_id, config)
    reps = info.get("obstacle_replans") or []
    return {"case_id": case_id, "failed": row["failed"], "failure_time": row["failure_time"],
            "world": row["world"], "outcome": row["mission_outcome"],
            "ending": ending(info) if row["mission_outcome"] == "no_path" else None,
            "rotor_loss_replan": info.get("replan_message"),
            "obstacle_replans": len(reps),
            "obstacle_replans_found": sum(bool(r.get("success")) for r in reps),
            "blocked_time_s": info.get("blocked_time_s"),
            "goal_error_m": info.get("goal_error_m"),
            "evasions": info.get("evasions"), "strike_with": row.get("strike_with")}


def table(paths, cap: int) -> str:
    """The markdown table of the JSON-lines files ``paths`` (one path or
    several, e.g. two processes' halves; a case in two is taken once)."""
    rows = {}
    for path in [paths] if isinstance(paths, str) else paths:
        with open(path) as f:
            for line in f:
                if line.strip():
                    r = json.loads(line)
                    rows.setdefault(r["case_id"], r)
    rows = [rows[k] for k in sorted(rows)]
    out = ["| case | rotors | world | lost at [s] | outcome | ending | obstacle replans "
           "(found a path) | held [s] | from the goal [m] |",
           "|---:|---|---|---:|---|---|---:|---:|---:|"]
    for r in rows:
        reps = f"{r['obstacle_replans']} ({r['obstacle_replans_found']})" + \
            (", the cap" if r["obstacle_replans"] >= cap else "")
        ge = "-" if r["goal_error_m"] is None else f"{r['goal_error_m']:.2f}"
        held = "-" if r["blocked_time_s"] is None else f"{r['blocked_time_s']:.1f}"
        out.append(f"| {r['case_id']} | {r['failed']} | {r['world']} | {r['failure_time']:.2f} | "
                   f"{r['outcome']} | {r['ending'] or '-'} | {reps} | {held} | {ge} |")
    n = collections.Counter(r["ending"] for r in rows if r["outcome"] == "no_path")
    out.append("")
    out.append(f"{len(rows)} cases; outcomes: " + ", ".join(
        f"{k} {v}" for k, v in sorted(collections.Counter(r["outcome"] for r in rows).items())))
    for k, v in n.most_common():
        out.append(f"- {v} no_path: {ENDINGS.get(k, k)}")
    capped = sum(r["obstacle_replans"] >= cap for r in rows if r["outcome"] == "no_path")
    out.append(f"- {capped} no_path reached the obstacle-replan cap ({cap})")
    return "\n".join(out)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("spec", nargs="?", help="the campaign spec (YAML)")
    ap.add_argument("--cases", help="case ids, e.g. 2,3,10-12")
    ap.add_argument("--out", help="JSON-lines file to append to")
    ap.add_argument("--config", default=None, help="configuration overrides (YAML)")
    ap.add_argument("--table", metavar="FILE", nargs="+",
                    help="print the table of JSON-lines files (a case in two: once)")
    a = ap.parse_args(argv)
    cap = load_config(a.config).planner.max_obstacle_replans
    if a.table:
        for path in a.table:
            if not os.path.exists(path):
                ap.error(f"--table {path!r}: no such file")
        print(table(a.table, cap))
        return 0
    if not (a.spec and a.cases and a.out):
        ap.error("give a spec, --cases and --out (or --table FILE)")
    try:
        ids = parse_ids(a.cases, load_campaign(a.spec, a.config).spec.cases)
    except ValueError as e:  # a bad id, spec or configuration file
        ap.error(str(e))
    try:  # before any flight: a path that cannot be written is said at once
        with open(a.out, "a"):
            pass
    except OSError as e:
        ap.error(f"--out {a.out!r}: cannot be written ({e.strerror})")
    done = set()
    if os.path.exists(a.out):
        with open(a.out) as f:
            done = {json.loads(line)["case_id"] for line in f if line.strip()}
    for i in ids:
        if i in done:
            continue
        try:
            r = record(a.spec, i, a.config)
        except ValueError as e:  # a bad case id, spec or configuration file
            ap.error(str(e))
        with open(a.out, "a") as f:
            f.write(json.dumps(r) + "\n")
        print(f"case {i}: {r['outcome']} ({r['ending']})", flush=True)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
