"""The mover study's 200 ids at one mission code (issue 21): the rows of
``docs/studies/moving_s15`` and ``moving_s16`` joined, against the same ids
flown in sessions 12-14 (``moving_s12``-``moving_s14``), printed as the
Markdown that docs/planning.md quotes ("Sessions 15-17: the mover study's 200
ids at the sector-order code").  The doc test compares the two::

    python -m rotorloss_drake.studies.mover_study [--studies docs/studies]

``--compare DIR``: a lever's rows (flown with ``--config``) against the same
ids at the default code, the outcome transition and its failing missions.
``--base NAME ...`` (with ``--compare``): the rows to compare against, results
directories under ``--studies`` (default ``moving_s15 moving_s16``; e.g.
``moving_fresh_s15`` for the fresh-seed spec, or another lever's directory).
``--capped DIR ...``: a lever that acts only after the replan cap, flown on
the capped ids, and the study's counts with it.  ``--budget DIR ...``: one
that acts only once a mission has flown ``planner.flown_budget`` candidate
flights.
"""

import argparse
import pathlib

import numpy as np

from ..campaign.results import union_rows
from ..campaign.summary import cause
from ..campaign.tables import compare_outcomes, mover_tables, segment_table

KINDS = ("reached_goal", "crashed", "no_path")
BEFORE = ("moving_s12", "moving_s13", "moving_s14")
AFTER = ("moving_s15", "moving_s16")


def rows_in(dirs):
    """Rows of the results directories ``dirs`` (a path, or several), by case
    id (:func:`campaign.results.union_rows`: one spec, and an id flown in two
    of them is an error - the union must be one code's)."""
    dirs = [dirs] if isinstance(dirs, (str, pathlib.Path)) else list(dirs)
    rows, _, _ = union_rows([str(d) for d in dirs])
    return {r["case_id"]: r for r in rows}


def rows_of(studies, names):
    """:func:`rows_in` of the directories ``names`` under ``studies``."""
    return rows_in([pathlib.Path(studies) / d for d in names])


def counts(rows):
    """(reached the goal, struck, no_path) of ``rows``."""
    return tuple(sum(r["mission_outcome"] == k for r in rows) for k in KINDS)


def failures(rows) -> str:
    """The missions of ``rows`` that did not reach the goal, one table row each."""
    out = ["| case | rotors | world | failure at [s] | outcome | cause |",
           "|---:|---|---|---:|---|---|"]
    for r in sorted(rows, key=lambda r: r["case_id"]):
        if r["mission_outcome"] != "reached_goal":
            out.append(f"| {r['case_id']} | {r['failed']} | {r['world']} | "
                       f"{r['failure_time']:.2f} | {r['mission_outcome']} | {cause(r)} |")
    return "\n".join(out)


def wall_line(rows, what) -> str:
    w = [r["wall_s"] for r in rows]
    return (f"Wall time, {len(rows)} {what}: median {np.median(w):.0f} s, 90th percentile "
            f"{np.percentile(w, 90):.0f} s per mission.")


def later_lines(studies="docs/studies"):
    """The rows of ``moving_s16`` (the ids session 15 did not fly) against
    the same ids in sessions 12-14."""
    old = rows_of(studies, BEFORE)
    rows = sorted(rows_of(studies, AFTER[1:]).values(), key=lambda r: r["case_id"])
    ids = [r["case_id"] for r in rows]
    a, b = counts([old[i] for i in ids if i in old]), counts(rows)
    return [
        f"**{len(ids)} ids not in session 15's rows:** before {a[0]} / {a[1]} / {a[2]}, after "
        f"**{b[0]} / {b[1]} / {b[2]}** (reached the goal / struck / `no_path`).",
        "",
        compare_outcomes([old[i] for i in ids if i in old], rows),
        "",
        failures(rows),
        "",
        wall_line(rows, "rows of moving_s16"),
    ]


def cap_line(studies="docs/studies", cap=12) -> str:
    """How many of the joined study's missions used all ``cap`` obstacle
    replans, by outcome."""
    rows = list(rows_of(studies, AFTER).values())
    parts = []
    for k, name in zip(KINDS, ("reached the goal", "struck", "ended `no_path`")):
        sub = [r for r in rows if r["mission_outcome"] == k]
        parts.append(f"{sum((r['obstacle_replans'] or 0) >= cap for r in sub)} of the "
                     f"{len(sub)} that {name}")
    return f"Missions that used all {cap} obstacle replans: " + ", ".join(parts) + "."


def union_lines(studies="docs/studies"):
    """The Markdown lines of the joined study (see the module docstring)."""
    old = rows_of(studies, BEFORE)
    new = rows_of(studies, AFTER)
    ids = sorted(new)
    rows = [new[i] for i in ids]
    a = counts(rows)
    n = len(rows)
    b = counts([old[i] for i in ids if i in old])
    return [
        f"**{n} of the 200 ids at the sector-order code: {a[0]} reached the goal "
        f"({100 * a[0] / n:.1f} %), {a[1]} struck ({100 * a[1] / n:.1f} %), {a[2]} `no_path`** "
        f"(the same ids in sessions 12-14: {b[0]} / {b[1]} / {b[2]}).",
        "",
        compare_outcomes([old[i] for i in ids if i in old], rows),
        "",
        mover_tables(rows, flown_on_after_cap=False),
        "",
        segment_table(rows),
        "",
        cap_line(studies),
        "",
        wall_line(rows, "rows (sessions 15-17)"),
    ]


def lever_lines(lever_dir, studies="docs/studies", base=AFTER, only=None, base_rows=None):
    """A lever's rows (one results directory, or several of one spec
    joined) against the same ids in ``base`` (results directories under
    ``studies``; default: the 200 ids at the default code; ``base_rows``:
    those rows, already read); ``only``: of these ids only (a sample as it
    stood when a section was written)."""
    base = rows_of(studies, base) if base_rows is None else base_rows
    lever = rows_in(lever_dir)
    ids = sorted(set(lever) & set(base) & (set(base) if only is None else set(only)))
    a, b = counts([base[i] for i in ids]), counts([lever[i] for i in ids])
    return [
        f"**{len(ids)} ids ({', '.join(map(str, ids))}):** before {a[0]} / {a[1]} / {a[2]}, "
        f"after **{b[0]} / {b[1]} / {b[2]}** (reached the goal / struck / `no_path`).",
        "",
        compare_outcomes([base[i] for i in ids], [lever[i] for i in ids]),
        "",
        failures([lever[i] for i in ids]),
        "",
        wall_line([base[i] for i in ids], "rows at the default code"),
        wall_line([lever[i] for i in ids], "rows with the lever"),
    ]


def capped_lines(lever_dirs, cap=12, studies="docs/studies", base=AFTER):
    """A lever that acts only once a mission has used ``cap`` obstacle
    replans (``planner.max_obstacle_replans`` raised): flown on the ids whose
    default row used all ``cap``, its rows replace those, and every other
    row stands as flown (a mission with fewer replans flies the same).
    The study's counts with the lever, and the ids still to fly.  ``base``:
    the default code's directories under ``studies``."""
    base = rows_of(studies, base)
    lever = rows_in(lever_dirs)
    capped = sorted(i for i, r in base.items() if (r["obstacle_replans"] or 0) >= cap)
    flown = [i for i in capped if i in lever]
    left = [i for i in capped if i not in lever]
    rows = [lever[i] if i in flown else r for i, r in sorted(base.items())]
    a, b = counts([base[i] for i in flown]), counts([lever[i] for i in flown])
    n = len(rows)
    c = counts(rows)
    return [
        f"**{len(flown)} of the {len(capped)} ids that used all {cap} replans:** before "
        f"{a[0]} / {a[1]} / {a[2]}, after **{b[0]} / {b[1]} / {b[2]}** (reached the goal / "
        "struck / `no_path`).",
        "",
        compare_outcomes([base[i] for i in flown], [lever[i] for i in flown]),
        "",
        failures([lever[i] for i in flown]),
        "",
        f"**The study with the lever, {n} ids** (its rows for these {len(flown)}, the default's "
        f"for the rest): {c[0]} reached the goal ({100 * c[0] / n:.1f} %), {c[1]} struck "
        f"({100 * c[1] / n:.1f} %), {c[2]} `no_path`"
        + (f"; {len(left)} capped ids not flown with it yet." if left else "."),
        "",
        wall_line([base[i] for i in flown], "rows at the default code"),
        wall_line([lever[i] for i in flown], "rows with the lever"),
    ]


# The row fields that tell whether two flights of one id flew alike.
FLOWN_ALIKE = ("mission_outcome", "strike", "min_clearance_moving_m", "route_time_s",
               "obstacle_replans", "max_excursion_m")


def acted(wider_dirs, base) -> list:
    """The ids whose rows in ``wider_dirs`` differ from ``base`` (rows by id)
    in a field of :data:`FLOWN_ALIKE`: where a lever acted at all."""
    wider = rows_in(wider_dirs)
    return sorted(i for i in wider if i in base
                  and any(wider[i][k] != base[i][k] for k in FLOWN_ALIKE))


def within_lines(lever_dirs, wider_dirs, studies="docs/studies", base=AFTER):
    """A lever that acts only where a wider one acted (it fires on a subset
    of the wider lever's conditions, so a mission the wider lever left as
    the default's flies the default's flight with it too): flown on the ids
    where the wider lever's rows differ from the default's (:func:`acted`),
    its rows replace those, and every other row stands as the default's."""
    base = rows_of(studies, base)
    lever = rows_in(lever_dirs)
    where = acted(wider_dirs, base)
    flown = [i for i in where if i in lever]
    left = [i for i in where if i not in lever]
    rows = [lever[i] if i in flown else r for i, r in sorted(base.items())]
    n, c = len(rows), counts(rows)
    return lever_lines(lever_dirs, studies, (), only=flown, base_rows=base) + [
        "",
        f"**The study with the lever, {n} ids** (its rows for the {len(flown)} ids where the "
        f"wider lever acted, the default's for the other {n - len(flown)}): {c[0]} reached "
        f"the goal ({100 * c[0] / n:.1f} %), {c[1]} struck ({100 * c[1] / n:.1f} %), "
        f"{c[2]} `no_path`" + (f"; {len(left)} ids not flown with it yet." if left else "."),
    ]


def budget_lines(lever_dirs, budget=150, studies="docs/studies", base=AFTER):
    """A lever that acts only once a mission has flown ``budget`` candidate
    flights (``planner.flown_budget`` raised): up to that point the mission
    flies as at the default code, so a lever row that flew fewer
    (``flown_candidates`` < ``budget``) is a check that the row equals the
    default's.  The rows where it acted against the default's, and the
    study's counts with the lever (its rows where flown, the default's for
    the ids not flown)."""
    base = rows_of(studies, base)
    lever = rows_in(lever_dirs)
    flown = sorted(i for i in lever if i in base)
    used = [i for i in flown if (lever[i]["flown_candidates"] or 0) >= budget]
    rest = [i for i in flown if i not in used]
    same = [i for i in rest if all(lever[i][k] == base[i][k] for k in FLOWN_ALIKE)]
    differ = sorted(set(rest) - set(same))
    goal_rest = [i for i in rest if base[i]["mission_outcome"] == "reached_goal"]
    most = max(goal_rest, key=lambda i: lever[i]["flown_candidates"] or 0, default=None)
    rows = [lever[i] if i in lever else r for i, r in sorted(base.items())]
    n, c = len(rows), counts(rows)
    out = [f"**{len(flown)} ids flown with the lever:** {len(used)} of them flew {budget} "
           f"candidate flights or more, where the lever acts; of the other {len(rest)}, "
           f"{len(same)} rows equal the default's in every compared field"
           + (f" (not: {', '.join(map(str, differ))})" if differ else "") + "."]
    if most is not None:
        out += ["", f"Of the {len(goal_rest)} flown ids that reached the goal at the default "
                f"code and flew fewer than {budget}, the most candidate flights: "
                f"{lever[most]['flown_candidates']} (case {most})."]
    if used:
        out += [""] + lever_lines(lever_dirs, studies, (), only=used, base_rows=base)
    unknown = sum(base[i].get("flown_candidates") is None for i in base if i not in lever)
    caveat = (f"; {unknown} of those default rows do not record `flown_candidates`, so "
              "whether the lever would act on them is not known: these counts hold if it "
              "acts on none" if unknown else "")
    out += ["", f"**The study with the lever, {n} ids** (its rows for the {len(flown)} ids "
            f"flown, the default's for the other {n - len(flown)}{caveat}): {c[0]} reached "
            f"the goal ({100 * c[0] / n:.1f} %), {c[1]} struck ({100 * c[1] / n:.1f} %), "
            f"{c[2]} `no_path`."]
    return out


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--studies", default="docs/studies", help="the studies' directory")
    ap.add_argument("--compare", metavar="DIR", nargs="+", default=None,
                    help="a lever's results directories (joined), against the default "
                         "code's rows")
    ap.add_argument("--base", metavar="NAME", nargs="+", default=list(AFTER),
                    help="with --compare or --capped: the results directories under "
                         "--studies to compare against (default: %(default)s)")
    ap.add_argument("--within", metavar="DIR", nargs="+", default=None,
                    help="with --compare: a wider lever's results directories; the lever "
                         "was flown where those differ from --base, the rest stand")
    ap.add_argument("--budget", metavar="DIR", nargs="+", default=None,
                    help="the results directories of a lever that acts only once a mission "
                         "has flown planner.flown_budget (150) candidate flights")
    ap.add_argument("--capped", metavar="DIR", nargs="+", default=None,
                    help="the results directories of a lever that acts only after the "
                         "replan cap, flown on the capped ids")
    a = ap.parse_args(argv)
    try:
        if a.capped:
            lines = capped_lines(a.capped, studies=a.studies, base=tuple(a.base))
        elif a.budget:
            lines = budget_lines(a.budget, studies=a.studies, base=tuple(a.base))
        elif a.compare and a.within:
            lines = within_lines(a.compare, a.within, a.studies, tuple(a.base))
        elif a.compare:
            lines = lever_lines(a.compare, a.studies, tuple(a.base))
        else:
            lines = later_lines(a.studies) + [""] + union_lines(a.studies)
    except ValueError as e:  # ResultsError is one: a directory without results
        ap.error(str(e))
    print("\n".join(lines))


if __name__ == "__main__":
    main()
