"""Where issue 21's targets stand: each target of the mission-safety issue
computed from the recorded study rows (``docs/studies``), for the default
code and for each lever flown on a whole study, as the Markdown table that
docs/planning.md quotes at the head of its mover sections ("Where issue 21
stands").  The doc test compares the two::

    python -m rotorloss_drake.studies.standing [--studies docs/studies]

A study flown on part of its ids only is reported as the sample it is
("86 of 200 ids"), never as the study's rate.
"""

import argparse
import dataclasses as dc
import pathlib
from typing import Optional, Sequence

import numpy as np

from ..campaign.stats import rate_with_interval
from .mover_study import rows_of


@dc.dataclass(frozen=True)
class Code:
    """One mission code's study directories (under ``--studies``); an
    empty tuple: not flown at that code."""

    name: str
    movers: Sequence[str] = ()
    static: Sequence[str] = ()
    fresh: Sequence[str] = ()
    movers_residual: Sequence[str] = ()
    static_residual: Sequence[str] = ()


#: The default code (the mover study's rows of session 20, whose levers are
#: the default since; the static study's of sessions 15 and 19; the
#: residual detector's samples: among movers of sessions 21-24, on the
#: static study of session 26) and the levers flown on a
#: whole study.
CODES = (
    Code("default code",
         movers=("moving_s20_all_a", "moving_s20_all_b"),
         static=("static_s15", "static_s19", "static_s19_b"),
         fresh=("moving_fresh_s20_all_a", "moving_fresh_s20_all_b"),
         movers_residual=("moving_s21_residual_a", "moving_s21_residual_b"),
         static_residual=("static_s26_residual_a", "static_s26_residual_b")),
    Code("`planner.brake_swings` (sessions 24-26)",
         movers=("moving_s24_brake_a", "moving_s24_brake_b"),
         static=("static_s24_brake_a", "static_s24_brake_b")),
)

MOVER_IDS, STATIC_IDS, FRESH_IDS = 200, 300, 49


def _rows(studies, names):
    if not names:
        return []
    return list(rows_of(studies, names).values())


def _contact(r) -> bool:
    return bool(r["strike"]) or r["mission_outcome"] == "crashed"


def _of(rows, total) -> str:
    return "" if len(rows) >= total else f" ({len(rows)} of {total} ids flown)"


def _mover_cell(rows, total) -> str:
    g = sum(r["mission_outcome"] == "reached_goal" for r in rows)
    s = sum(_contact(r) for r in rows)
    return (f"goal {rate_with_interval(g, len(rows))}; struck "
            f"{rate_with_interval(s, len(rows))}" + _of(rows, total))


def _static_cell(rows, total) -> str:
    ok = sum(not _contact(r) for r in rows)
    return f"without contact {rate_with_interval(ok, len(rows))}" + _of(rows, total)


def _early_cell(rows, total, before_s: float = 30.0) -> str:
    parts = []
    for s in sorted({r["failed"] for r in rows}):
        sub = [r for r in rows if r["failed"] == s and r["failure_time"] is not None
               and r["failure_time"] < before_s]
        ok = sum(not _contact(r) for r in sub)
        parts.append(f"rotor {s} {ok}/{len(sub)}")
    return ", ".join(parts) + _of(rows, total)


def _unpredicted_cell(rows, total) -> str:
    bad = sorted(r["case_id"] for r in rows if _contact(r) and not r["failure_in_exposure"])
    return (f"{len(bad)} unpredicted" + (f" ({', '.join(map(str, bad))})" if bad else "")
            + _of(rows, total))


def _wall_cell(rows, total) -> str:
    w = [r["wall_s"] for r in rows]
    return (f"median {np.median(w):.0f} s, 90th percentile {np.percentile(w, 90):.0f} s"
            + _of(rows, total))


def standing_lines(studies="docs/studies", codes: Optional[Sequence[Code]] = None):
    """The Markdown lines of the table (see the module docstring)."""
    codes = CODES if codes is None else codes
    data = [dict(movers=_rows(studies, c.movers), static=_rows(studies, c.static),
                 fresh=_rows(studies, c.fresh), mres=_rows(studies, c.movers_residual),
                 sres=_rows(studies, c.static_residual)) for c in codes]
    targets = [
        ("among movers: >= 90 % reach the goal, <= 1 % strike (oracle 0.1 s)",
         "movers", _mover_cell, MOVER_IDS),
        ("static fields: >= 98 % without contact",
         "static", _static_cell, STATIC_IDS),
        ("static, losses in the first 30 s: >= 98 % without contact, each rotor",
         "static", _early_cell, STATIC_IDS),
        ("no unpredicted strike (a contact after a loss outside the reported exposure), static",
         "static", _unpredicted_cell, STATIC_IDS),
        ("... among movers",
         "movers", _unpredicted_cell, MOVER_IDS),
        ("fields and mover patterns not used for tuning (`movers_fresh.yaml`)",
         "fresh", _mover_cell, FRESH_IDS),
        ("residual detector on noisy sensors, among movers",
         "mres", _mover_cell, MOVER_IDS),
        ("residual detector on noisy sensors, static",
         "sres", _static_cell, STATIC_IDS),
        ("a mover mission's wall time: median <= 10 s",
         "movers", _wall_cell, MOVER_IDS),
    ]
    out = ["| target | " + " | ".join(c.name for c in codes) + " |",
           "|---|" + "---|" * len(codes)]
    for name, key, cell, total in targets:  # a study not flown at a code: "not flown"
        out.append(f"| {name} | " + " | ".join(cell(d[key], total) if d[key] else "not flown"
                                               for d in data) + " |")
    out += ["", "Study directories (`docs/studies`): " + "; ".join(
        f"{c.name}: " + ", ".join(n for n in (*c.movers, *c.static, *c.fresh,
                                              *c.movers_residual, *c.static_residual))
        for c in codes) + "."]
    return out


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--studies", default="docs/studies", type=pathlib.Path)
    args = ap.parse_args(argv)
    print("\n".join(standing_lines(args.studies)))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
