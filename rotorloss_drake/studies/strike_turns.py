"""What each struck shuttle had just done (issue 21, session 28): the mover
strikes of a mission study re-flown at a code that records
``strike_mover_turned_s`` (mission.strikes.struck_mover), each with the
time from the struck shuttle's last turn to the strike, set against the
shuttle's period between two turns (its lane's length over its speed): if
the strikes had nothing to do with the turns, that time would be spread
evenly over the period, and the share of strikes within ``within`` s of a
turn would be about the sum of ``within`` / period over the strikes::

    python -m rotorloss_drake.studies.strike_turns moving_s28_strikes \\
        [--base DIR ...] [--within 3]
"""

import argparse
import json
import pathlib

from ..planning.movers import movers_of
from .mover_study import rows_of
from .standing import CODES

DEFAULT_ROWS = CODES[0].movers  # the mover study at the default code

WITHIN_S = 3.0  # [s] planner.mover_hold_time: a hold taken then is still flown


def struck_period(row) -> float:
    """The period [s] between two turns of the mover that a row's strike
    hit (the mover whose last turn came ``strike_mover_turned_s`` before
    the strike): its loop's length over its speed, over its turns per loop."""
    t = row["strike_time_s"]
    for m in movers_of(json.loads(row["moving_obstacles"])):
        t_turn, _ = m.last_turn(t)
        if t_turn is not None and abs((t - t_turn) - row["strike_mover_turned_s"]) < 1e-9:
            return m.perimeter / m.speed / m.turns_per_loop()
    raise ValueError(f"case {row['case_id']}: no mover turned "
                     f"{row['strike_mover_turned_s']} s before its strike")


def strike_turn_lines(studies, names, base=DEFAULT_ROWS, within: float = WITHIN_S):
    """The table and summary lines (see the module docstring) of the rows
    in ``names`` (directories under ``studies``) against ``base``."""
    rows = rows_of(studies, names)
    base_rows = rows_of(studies, base)
    movers = [r for r in rows.values() if r["strike"] and r["strike_with"] == "moving_obstacle"]
    out = ["| case | rotors | world | lost at [s] | struck at [s] | the shuttle turned [s] "
           "before | turn [deg] | its period between turns [s] | as the base row |",
           "|---:|---|---|---:|---:|---:|---:|---:|---|"]
    expected, near = 0.0, 0
    for r in sorted(movers, key=lambda r: r["case_id"]):
        b = base_rows.get(r["case_id"])
        same = b is not None and b["mission_outcome"] == r["mission_outcome"] and \
            abs(b["strike_time_s"] - r["strike_time_s"]) < 1e-6
        if r["strike_mover_turned_s"] is None:
            out.append(f"| {r['case_id']} | {r['failed']} | {r['world']} | "
                       f"{r['failure_time']:.2f} | {r['strike_time_s']:.2f} | no turn | - | - | "
                       f"{'yes' if same else 'no'} |")
            continue
        period = struck_period(r)
        expected += min(1.0, within / period)
        near += r["strike_mover_turned_s"] <= within
        out.append(f"| {r['case_id']} | {r['failed']} | {r['world']} | {r['failure_time']:.2f} | "
                   f"{r['strike_time_s']:.2f} | {r['strike_mover_turned_s']:.2f} | "
                   f"{r['strike_mover_turn_deg']:.0f} | {period:.2f} | "
                   f"{'yes' if same else 'no'} |")
    out += ["", f"{near} of {len(movers)} mover strikes came within {within:g} s of the struck "
            f"shuttle's last turn; {expected:.1f} would, were the strike times spread evenly "
            f"over each shuttle's period between turns."]
    return out


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("names", nargs="+", help="results directories under --studies")
    ap.add_argument("--studies", default="docs/studies")
    ap.add_argument("--base", nargs="+", default=list(DEFAULT_ROWS))
    ap.add_argument("--within", type=float, default=WITHIN_S)
    a = ap.parse_args(argv)
    try:
        lines = strike_turn_lines(pathlib.Path(a.studies), a.names, a.base, a.within)
    except ValueError as e:  # a directory without campaign results (ResultsError), a bad row
        ap.error(str(e))
    print("\n".join(lines))


if __name__ == "__main__":
    main()

