"""The paper's warehouse mission (issue 25), flown with each ``--on-loss``
choice: one rotor and two opposing rotors lost on the inspection route, and
a staged loss of three rotors (which always lands).  Writes one figure per
mission and a JSON summary, and prints a table::

    python examples/warehouse_missions.py --out docs/figures/warehouse --json out/wh.json

Each mission is ``rotorloss mission --world warehouse`` with the arguments
printed in the table (about 1-3 minutes each on a 2-core machine).
"""

import argparse
import json
import os
import sys

from rotorloss_drake.cli import main as cli

# (label, --failed/--failure-time pairs, --on-loss)
MISSIONS = [
    ("one_station", [("4", 30.0)], "station"),
    ("one_goal", [("4", 30.0)], "goal"),
    ("one_continue", [("4", 30.0)], "continue"),
    ("one_land", [("4", 30.0)], "land"),
    ("two_station", [("2,4", 30.0)], "station"),
    ("two_goal", [("2,4", 30.0)], "goal"),
    ("two_continue", [("2,4", 30.0)], "continue"),
    ("two_land", [("2,4", 30.0)], "land"),
    ("three_staged", [("2,4", 30.0), ("3", 40.0)], "station"),
]


def command(failures, on_loss):
    """The mission's command line (without the output options)."""
    a = ["mission", "--world", "warehouse", "--on-loss", on_loss, "--seed", "0"]
    for rotors, t in failures:
        a += ["--failed", rotors, "--failure-time", f"{t:g}"]
    return a


def markdown(rows) -> str:
    """The summary as the Markdown table of docs/planning.md."""
    out = ["| mission | command | outcome | inspection points visited | strike | closest "
           "approach, racks / forklifts [m] | touchdown [m/s] | flight [s] |",
           "|---|---|---|---:|---|---|---:|---:|"]
    for q in rows:
        mc = q["min_clearance_moving_m"]
        td = q["touchdown_speed_m_s"]
        out.append(f"| {q['label']} | `{q['command']}` | {q['outcome']} | {q['visited']} / "
                   f"{q['points']} | {q['strike'] or 'none'} | {q['min_clearance_m']:.3f} / "
                   + ("-" if mc is None else f"{mc:.3f}") + " | "
                   + ("-" if td is None else f"{td:.2f}") + f" | {q['flight_s']:.0f} |")
    return "\n".join(out)


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--out", default="out/warehouse", help="figure path prefix")
    p.add_argument("--json", default=None, help="write the summary here")
    p.add_argument("--only", default=None, help="comma list of mission labels")
    p.add_argument("--table", default=None, metavar="FILE.json",
                   help="print the Markdown table of a saved summary and exit")
    args = p.parse_args(argv)
    if args.table:
        with open(args.table) as fh:
            print(markdown(json.load(fh)))
        return 0
    os.makedirs(os.path.dirname(args.out) or ".", exist_ok=True)
    rows = []
    for label, failures, on_loss in MISSIONS:
        if args.only and label not in args.only.split(","):
            continue
        plot = f"{args.out}_{label}.png"
        tmp = f"{args.out}_{label}.json"
        cmd = command(failures, on_loss)
        a = cmd + ["--json", "--quiet", "--plot", plot]
        with open(tmp, "w") as fh:
            old, sys.stdout = sys.stdout, fh
            try:
                status = cli(a)
            finally:
                sys.stdout = old
        with open(tmp) as fh:
            r = json.load(fh)
        os.remove(tmp)
        visits = r.get("inspection_visits") or []
        rows.append({"label": label, "command": "rotorloss " + " ".join(cmd),
                     "exit": status, "outcome": r["outcome"], "on_loss": r.get("on_loss"),
                     "targets": r.get("loss_targets"),
                     "visited": sum(v["time_s"] is not None for v in visits),
                     "points": len(visits), "strike": r.get("strike_with"),
                     "min_clearance_m": r.get("min_clearance_m"),
                     "min_clearance_moving_m": r.get("min_clearance_moving_m"),
                     "touchdown_speed_m_s": r.get("touchdown_speed_m_s"),
                     "flight_s": r["flight"][-1][0], "figure": plot})
        q = rows[-1]
        print(f"{label:<14} {q['outcome']:<13} on-loss {q['on_loss']:<9} visited "
              f"{q['visited']}/{q['points']}  strike {q['strike']}  flight {q['flight_s']:.0f} s",
              flush=True)
    if args.json:
        with open(args.json, "w") as fh:
            json.dump(rows, fh, indent=1)
    return 0


if __name__ == "__main__":
    sys.exit(main())
