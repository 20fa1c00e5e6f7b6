"""Breakdown tables of a campaign's rows, as Markdown, for docs/reliability.md:
recovery by rotor set and by speed at the failure, detection delay and
vehicle-model error (in-flight campaigns); reached goals and strikes by world
and by whether the loss fell inside the route's exposure (mission
campaigns); and every failing case with its factors and cause.

Run ``python -m rotorloss_drake.campaign.tables DIR [DIR ...]``.
"""

import sys

from ..config import Config
from .results import ResultStore, union_rows
from .stats import rate_with_interval as _pct
from .summary import cause


def _bins(rows, key, edges, fmt):
    out = []
    for lo, hi in zip(edges[:-1], edges[1:]):
        sel = [r for r in rows if r.get(key) is not None and lo <= r[key] < hi]
        out.append((fmt(lo, hi), sel))
    return out


def _sets(rows):
    return sorted({r["failed"] for r in rows}, key=lambda s: (len(s.split(",")), s))


def _cross(rows, key, edges, fmt, title):
    sets = _sets(rows)
    lines = [f"| {title} | " + " | ".join(f"lost {s}" if s else "healthy" for s in sets)
             + " | all |",
             "|---|" + "---|" * (len(sets) + 1)]
    for label, sel in _bins(rows, key, edges, fmt):
        cells = []
        for s in sets + [None]:
            sub = [r for r in sel if s is None or r["failed"] == s]
            k = sum(r["outcome"] == "recovered" for r in sub)
            cells.append(f"{k}/{len(sub)}" if sub else "–")
        lines.append(f"| {label} | " + " | ".join(cells) + " |")
    return "\n".join(lines)


def inflight_tables(rows) -> str:
    rng = lambda lo, hi: f"{lo:g}–{hi:g}"  # noqa: E731
    parts = ["**Recovered by rotor set** (Wilson 95 % interval):", "",
             "| lost | recovered | crashed | not settled | errors | rate (95 %) |",
             "|---|---:|---:|---:|---:|---|"]
    for s in _sets(rows) + [None]:
        sub = [r for r in rows if s is None or r["failed"] == s]
        c = {o: sum(r["outcome"] == o for r in sub)
             for o in ("recovered", "crashed", "not_settled", "error")}
        label = "all" if s is None else (s or "none (healthy)")
        parts.append(f"| {label} | {c['recovered']} | {c['crashed']} | "
                     f"{c['not_settled']} | {c['error']} | {_pct(c['recovered'], len(sub))} |")
    parts += ["", "**Recovered / cases, by speed at the failure [m/s]:**", "",
              _cross(rows, "speed_at_failure_m_s", [0.0, 0.5, 1.0, 1.5, 2.0, 2.5, 3.01], rng,
                     "speed")]
    parts += ["", "**... by failure time [s] after the start of the cruise (the four-rotor loop "
              "brakes hardest at the start), at speeds of 1 m/s and above:**", "",
              _cross([r for r in rows if (r.get("speed_at_failure_m_s") or 0) >= 1.0],
                     "failure_time", [0.0, 0.025, 0.05, 0.075, 0.1, 0.2, 0.3001], rng,
                     "failure time")]
    parts += ["", "**... by detection delay [s]:**", "",
              _cross(rows, "detection_delay", [0.05, 0.1, 0.15, 0.2001], rng, "delay")]
    # The first campaign's 0.9-1.1, widened to 0.85-1.15 when a row lies outside it
    # (the second campaign): no row may fall out of the table.
    masses = [r["mass_scale"] for r in rows if r.get("mass_scale") is not None]
    edges = [0.9, 0.95, 1.0, 1.05, 1.1001]
    if masses and (min(masses) < 0.9 or max(masses) >= 1.1001):
        edges = [0.85, 0.9, 0.95, 1.0, 1.05, 1.1, 1.1501]
    parts += ["", "**... by mass scale (the controllers assume 1):**", "",
              _cross(rows, "mass_scale", edges, rng, "mass scale")]
    return "\n".join(parts)


def cause_groups(rows) -> str:
    """The failing in-flight cases grouped by what they share (counts)."""
    crashed = [r for r in rows if r["outcome"] == "crashed"]
    early = [r for r in crashed if r["failure_time"] < 0.075
             and (r.get("speed_at_failure_m_s") or 0) >= 1.0]
    ns = [r for r in rows if r["outcome"] == "not_settled"]
    near = [r for r in ns if r["final_error_m"] is not None and r["final_error_m"] < 0.5]
    heavy = [r for r in near if r["mass_scale"] > 1.05]
    low = [r for r in rows if r["outcome"] == "recovered"
           and r["min_altitude_m"] is not None and r["min_altitude_m"] < 0.25]
    allfast = [r for r in rows if r["failure_time"] < 0.075
               and (r.get("speed_at_failure_m_s") or 0) >= 1.0]
    lines = ["| group | cases |", "|---|---:|",
             f"| crashed | {len(crashed)} |",
             f"| ... lost within 0.075 s of the start of a brake from >= 1 m/s | {len(early)} "
             f"(of {len(allfast)} cases there) |",
             f"| ... other | {len(crashed) - len(early)} |",
             f"| not settled | {len(ns)} |",
             f"| ... within 0.5 m of the hold point at the end (band 0.3 m) | {len(near)} |",
             f"| ... of which heavier than the design by more than 5 % | {len(heavy)} |",
             f"| ... farther than 0.5 m | {len(ns) - len(near)} |",
             f"| recovered, but the centre of mass came within the hull radius (0.25 m) of the "
             f"ground: the hull would touch it | {len(low)} |"]
    return "\n".join(lines)


def mission_tables(rows) -> str:
    parts = ["| world | lost | missions | reached goal | strikes | other crashes | no path |",
             "|---|---|---:|---:|---:|---:|---:|"]
    worlds = sorted({r["world"] for r in rows})
    for w in worlds + [None]:
        for s in _sets(rows) + [None]:
            sub = [r for r in rows if (w is None or r["world"] == w)
                   and (s is None or r["failed"] == s)]
            if not sub or (w is None and s is not None):
                continue
            strikes = sum(bool(r["strike"]) for r in sub)
            crashes = sum(r["mission_outcome"] == "crashed" and not r["strike"] for r in sub)
            reached = sum(r["mission_outcome"] == "reached_goal" for r in sub)
            parts.append(f"| {w or 'all'} | {s or 'all'} | {len(sub)} | "
                         f"{_pct(reached, len(sub))} | {strikes} | {crashes} | "
                         f"{sum(r['mission_outcome'] == 'no_path' for r in sub)} |")
    inside = [r for r in rows if r["failure_in_exposure"]]
    outside = [r for r in rows if r["failure_in_exposure"] is False]
    parts += ["", "| loss | missions | strikes |", "|---|---:|---:|",
              f"| inside the route's exposure | {len(inside)} | "
              f"{sum(bool(r['strike']) for r in inside)} |",
              f"| outside it | {len(outside)} | {sum(bool(r['strike']) for r in outside)} |"]
    return "\n".join(parts)


SEGMENT_EDGES_S = (0.0, 15.0, 30.0, 45.0, 60.0, float("inf"))  # failure time bins [s]


def segment_table(rows, edges=SEGMENT_EDGES_S) -> str:
    """Missions by where along the route the loss came (its time from the
    start [s], the route's first stretch apart: a study that samples the
    loss uniformly along the route dilutes it), per lost rotor set: missions
    without contact / missions, and the strikes' case ids."""
    sets = _sets(rows)
    head = ["| loss at [s] | " + " | ".join(f"lost {s}" for s in sets) +
            " | all | struck (case ids) |", "|---|" + "---:|" * (len(sets) + 1) + "---|"]
    body = []
    for lo, hi in zip(edges[:-1], edges[1:]):
        sel = [r for r in rows
               if r.get("failure_time") is not None and lo <= r["failure_time"] < hi]
        if not sel:
            continue
        cells = []
        for s in sets + [None]:
            sub = [r for r in sel if s is None or r["failed"] == s]
            ok = sum(not r["strike"] and r["mission_outcome"] != "crashed" for r in sub)
            cells.append(f"{ok}/{len(sub)}" if sub else "–")
        bad = sorted(r["case_id"] for r in sel if r["strike"] or r["mission_outcome"] == "crashed")
        label = f"{lo:g}–{hi:g}" if hi != float("inf") else f"{lo:g} or later"
        body.append(f"| {label} | " + " | ".join(cells) + " | "
                    + (", ".join(map(str, bad)) or "–") + " |")
    return "\n".join(["**Without contact / missions, by the loss's time along the route:**", ""]
                     + head + body)


def health_table(rows) -> str:
    """Partial losses (``factors.health``): by the effectiveness h the failed
    rotors kept, how many recovered, how many were decided lost (the detector's
    h*) and the largest final error [m]."""
    parts = ["| h | cases | recovered | decided lost | declared weak, flown on four | "
             "largest final error [m] |", "|---:|---:|---:|---:|---:|---:|"]
    for h in sorted({round(r["health"], 4) for r in rows if r.get("health") is not None}):
        sub = [r for r in rows if r.get("health") is not None and round(r["health"], 4) == h]
        rec = sum(r["outcome"] == "recovered" for r in sub)
        lost = sum(bool(r["detected_rotors"]) for r in sub)
        weak = sum(bool(r["detected_faulty"]) and not r["detected_rotors"] for r in sub)
        err = [r["final_error_m"] for r in sub if r.get("final_error_m") is not None]
        worst = f"{max(err):.3f}" if err else "-"
        parts.append(f"| {h:g} | {len(sub)} | {rec} | {lost} | {weak} | {worst} |")
    return "\n".join(parts)


def staged_table(rows) -> str:
    """Staged missions (``factors.staged``): by the first set and the second,
    how many reached the goal or landed, struck, or ended otherwise."""
    parts = ["| first lost | then lost | missions | reached the goal or landed | strikes | "
             "other |", "|---|---|---:|---:|---:|---:|"]
    staged = [r for r in rows if r.get("staged")]
    keys = sorted({(r["failed"], r["stage_rotors"]) for r in staged})
    for key in keys + [None]:
        sub = [r for r in staged if key is None or (r["failed"], r["stage_rotors"]) == key]
        ok = sum(r["mission_outcome"] in ("reached_goal", "landed") for r in sub)
        strikes = sum(bool(r["strike"]) for r in sub)
        first, then = key or ("all", "all")
        parts.append(f"| {first} | {then} | {len(sub)} | {_pct(ok, len(sub))} | {strikes} | "
                     f"{len(sub) - ok - strikes} |")
    return "\n".join(parts)


def predictor_line(rows) -> str:
    """The swing predictor's error: flown minus predicted clearance of the
    first loss's transition [m] (negative: closer than predicted)."""
    e = sorted(r["transition_min_clearance_m"] - r["predicted_clearance_m"] for r in rows
               if r.get("predicted_clearance_m") is not None
               and r.get("transition_min_clearance_m") is not None)
    if not e:
        return ""

    def q(p):  # the nearest-rank percentile
        return e[min(len(e) - 1, max(0, int(round(p / 100.0 * (len(e) - 1)))))]
    return (f"Exposure predictor, flown minus predicted clearance after the loss over {len(e)} "
            f"missions: median {q(50):+.3f} m, 5th percentile {q(5):+.3f} m, 1st {q(1):+.3f} m, "
            f"worst {e[0]:+.3f} m.")


def _transition_s() -> float:
    """The failure transition's length after detection [s] (the default config)."""
    c = Config()
    tr = c.controller.transition
    return tr.hold_time + tr.ramp_time + c.planner.settle_after_transition


def strike_phase(r, transition_s: float) -> str:
    """When a mission's strike came: before the loss, in the failure
    transition (detection, hold, ramp and settling), or after it."""
    t, tf = r["strike_time_s"], r["failure_time"]
    if t < tf:
        return "before the loss"
    if t <= tf + (r["detection_delay"] or 0.0) + transition_s:
        return "in the failure transition"
    return "after the transition"


def mover_tables(rows, cap: int = 12, flown_on_after_cap: bool = True) -> str:
    """Missions among moving obstacles: outcomes by movers' count and by the
    fastest mover's speed, strikes by what was struck, and when the strikes
    came: after the obstacle-replan cap (``planner.max_obstacle_replans``,
    ``cap``: 12 by default) where the mission flew on after it
    (``flown_on_after_cap``, the code before the guard), else by phase."""
    def line(label, sub):
        st = [r for r in sub if r["strike"]]
        return (f"| {label} | {len(sub)} | "
                f"{_pct(sum(r['mission_outcome'] == 'reached_goal' for r in sub), len(sub))} | "
                f"{sum(r['strike_with'] == 'moving_obstacle' for r in st)} | "
                f"{sum(r['strike_with'] == 'pillar' for r in st)} | "
                f"{sum(r['strike_with'] == 'wall' for r in st)} | "
                f"{sum(r['strike_with'] == 'ground' for r in st)} | "
                f"{sum(r['mission_outcome'] == 'no_path' for r in sub)} |")
    parts = ["| missions | n | reached goal | mover strikes | pillar strikes | wall strikes | "
             "ground | no path |", "|---|---:|---:|---:|---:|---:|---:|---:|"]
    for m in sorted({r["movers"] for r in rows if r["movers"] is not None}):
        parts.append(line(f"{m} movers", [r for r in rows if r["movers"] == m]))
    for lo, hi in ((0.3, 0.6), (0.6, 0.8), (0.8, 1.01)):
        parts.append(line(f"fastest mover {lo:g}–{min(hi, 1.0):g} m/s",
                          [r for r in rows if r["mover_speed_max"] is not None
                           and lo <= r["mover_speed_max"] < hi]))
    parts.append(line("all", rows))
    st = [r for r in rows if r["strike"]]
    if flown_on_after_cap:
        capped = sum((r["obstacle_replans"] or 0) >= cap for r in st)
        parts += ["", f"Strikes after the {cap}th obstacle replan (the cap, after which the "
                  f"last plan is flown on): {capped} of {len(st)}."]
        return "\n".join(parts)
    ts = _transition_s()
    phases = ("before the loss", "in the failure transition", "after the transition")
    parts += ["", "| strike | mover | pillar | wall | all | ... of them after a loss inside "
              "the route's exposure | the others (at most 12 listed) |",
              "|---|---:|---:|---:|---:|---:|---|"]
    for ph in phases:
        sub = [r for r in st if strike_phase(r, ts) == ph]
        out = [r for r in sub if not r["failure_in_exposure"]]
        ids = ", ".join(f"{r['case_id']} ({r['strike_with'].replace('moving_obstacle', 'mover')})"
                        for r in out) if len(out) <= 12 else f"{len(out)} cases"
        parts.append(f"| {ph} | " + " | ".join(
            str(sum(r["strike_with"] == w for r in sub))
            for w in ("moving_obstacle", "pillar", "wall")) + f" | {len(sub)} | "
            f"{len(sub) - len(out)} | {ids or '–'} |")
    capped = sum((r["obstacle_replans"] or 0) >= cap for r in st)
    parts += ["", f"Strikes in missions that used all {cap} obstacle replans (the vehicle "
              f"still senses, holds and evades after them): {capped} of {len(st)}."]
    late = [r for r in st if strike_phase(r, ts) == "after the transition"]
    if late:
        v = [r["mover_speed_max"] for r in late]
        parts += ["", f"Strikes after the transition: fastest mover {min(v):.2f}–{max(v):.2f} "
                  f"m/s, {sum(x >= 0.8 for x in v)} of {len(v)} at 0.8 m/s or more."]
    ok = [r for r in rows if r["mission_outcome"] == "reached_goal"]
    if ok:
        import statistics
        parts += ["", f"Missions that reached the goal: closest approach of the hull to a "
                  f"mover {min(r['min_clearance_moving_m'] for r in ok):.3f} m; median "
                  f"{statistics.median(r['obstacle_replans'] for r in ok):g} obstacle "
                  "replans."]
    return "\n".join(parts)


def on_loss_table(rows) -> str:
    """Mission outcomes per after-loss choice (``on_loss``), and all: the
    warehouse campaign's table (docs/reliability.md)."""
    import collections
    out = ["| on loss | missions | reached the target | landed | struck | `no_path` |",
           "|---|---:|---:|---:|---:|---:|"]
    for ol in ("station", "goal", "continue", "land", None):
        sub = [r for r in rows if ol is None or r.get("on_loss") == ol]
        c = collections.Counter(r["mission_outcome"] for r in sub)
        out.append(f"| {ol or 'all'} | {len(sub)} | {c['reached_goal']} | {c['landed']} | "
                   f"{c['crashed']} | {c['no_path']} |")
    return "\n".join(out)


def compare_outcomes(old_rows, new_rows) -> str:
    """The same case ids flown by two versions: how many moved from each
    mission outcome (rows) to each (columns)."""
    old = {r["case_id"]: r for r in old_rows}
    new = {r["case_id"]: r for r in new_rows}
    ids = sorted(set(old) & set(new))
    kinds = ("reached_goal", "crashed", "no_path")
    if any(r[i]["mission_outcome"] == "landed" for r in (old, new) for i in ids):
        kinds = ("reached_goal", "landed", "crashed", "no_path")  # (a hover-and-land mission)

    def kind(r):
        return r["mission_outcome"] if r["mission_outcome"] in kinds else "error"
    cols = kinds + ("error",)
    lines = [f"| {len(ids)} cases: before \\ after | " + " | ".join(cols) + " | all |",
             "|---|" + "---:|" * (len(cols) + 1)]
    for a in cols:
        sub = [i for i in ids if kind(old[i]) == a]
        if not sub:
            continue
        lines.append(f"| {a} | " + " | ".join(
            str(sum(kind(new[i]) == b for i in sub)) for b in cols) + f" | {len(sub)} |")
    worse = [i for i in ids if kind(old[i]) == "reached_goal" and kind(new[i]) == "crashed"]
    if worse:
        lines += ["", "Reached the goal before, crashed after: cases "
                  + ", ".join(map(str, worse)) + "."]
    return "\n".join(lines)


def failing_table(rows, mission: bool) -> str:
    bad = sorted((r for r in rows if r["outcome"] != "recovered"), key=lambda r: r["case_id"])
    if not bad:
        return "No failing case."
    if mission:
        head = ["| case | world | lost | route seed | route fraction | outcome | cause |",
                "|---:|---|---|---:|---:|---|---|"]
        body = [f"| {r['case_id']} | {r['world']} | {r['failed']} | {r['route_seed']} | "
                f"{r['route_fraction']:.3f} | {r['mission_outcome']} | {cause(r)} |" for r in bad]
    else:
        head = ["| case | lost | speed at failure [m/s] | heading [°] | delay [s] | mass | "
                "inertia | k | outcome | cause |",
                "|---:|---|---:|---:|---:|---:|---:|---:|---|---|"]
        body = [f"| {r['case_id']} | {r['failed']} | {r['speed_at_failure_m_s']:.2f} | "
                f"{r['heading_deg']:.0f} | {r['detection_delay']:.3f} | {r['mass_scale']:.3f} | "
                f"{r['inertia_scale']:.3f} | {r['thrust_coefficient_scale']:.3f} | "
                f"{r['outcome']} | {cause(r)} |" for r in bad]
    return "\n".join(head + body)


def guarded(store) -> bool:
    """Was the campaign flown by the code that guards the route for the whole
    mission (its config has ``planner.max_blocked_time``)?"""
    return "max_blocked_time" in str(store.manifest.get("config", ""))


USAGE = ("usage: python -m rotorloss_drake.campaign.tables DIR [DIR ...]\n"
         "       python -m rotorloss_drake.campaign.tables --compare OLD_DIR NEW_DIR\n"
         "       python -m rotorloss_drake.campaign.tables --union DIR DIR [DIR ...]\n"
         "Prints the Markdown tables of campaign results directories, or the outcome\n"
         "transition between two runs on the same case ids, or (--union) the tables\n"
         "of one campaign flown into several directories, as one.")


def _print_tables(rows, store):
    mission = bool(store.manifest.get("spec", {}).get("mission"))
    print(mission_tables(rows) if mission else inflight_tables(rows))
    if mission:
        print()
        print(segment_table(rows))
    if mission and any(r.get("staged") for r in rows):
        print()
        print(staged_table(rows))
    if mission and predictor_line(rows):
        print()
        print(predictor_line(rows))
    if mission and any(r.get("on_loss") for r in rows):
        print()
        print(on_loss_table(rows))
    if mission and any(r.get("movers") for r in rows):
        print()
        print(mover_tables(rows, flown_on_after_cap=not guarded(store)))
    if not mission and any((r.get("health") or 0.0) > 0.0 for r in rows):
        print()
        print(health_table(rows))
    if not mission:
        print()
        print(cause_groups(rows))
    print()
    print(failing_table(rows, mission))


def main(argv=None):
    argv = list(sys.argv[1:] if argv is None else argv)
    if not argv or argv[0] in ("-h", "--help"):
        print(USAGE)
        return
    if argv[:1] == ["--compare"]:
        if len(argv) != 3:
            raise SystemExit("usage: python -m rotorloss_drake.campaign.tables "
                             "--compare OLD_DIR NEW_DIR")
        print(compare_outcomes(ResultStore.reader(argv[1]).read_rows(),
                               ResultStore.reader(argv[2]).read_rows()))
        return
    if argv[:1] == ["--union"]:
        if len(argv) < 3:
            raise SystemExit("usage: python -m rotorloss_drake.campaign.tables "
                             "--union DIR DIR [DIR ...]")
        try:
            rows, store, line = union_rows(argv[1:])
        except ValueError as e:
            raise SystemExit(f"--union: {e}")
        print(line)
        _print_tables(rows, store)
        return
    for d in argv:
        store = ResultStore.reader(d)
        rows = store.read_rows()
        print(f"<!-- rotorloss_drake.campaign.tables {d}: {len(rows)} rows -->")
        _print_tables(rows, store)


if __name__ == "__main__":
    main()
