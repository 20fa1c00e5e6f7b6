"""One campaign case flown again with its mission report printed: the
obstacle replans (time, found a path, FLYs simulated, whether the root was
the converged hover), the flown choices of holds and evasions, the failure
transition's hold point and the strike - what docs/planning.md's analyses of
single mover-study cases quote::

    python -m rotorloss_drake.studies.mover_case examples/campaigns/movers.yaml 159 \
        [--config examples/configs/settled_replans.yaml] [--after 130]
"""

import argparse

from ..campaign import cases
from ..campaign.load import load_campaign


def fly(spec, case_id, config=None):
    """(row, mission report) of case ``case_id`` of campaign ``spec``."""
    captured = {}
    run = cases.run_mission

    def keep(*a, **k):
        captured["r"] = r = run(*a, **k)
        return r
    cases.run_mission = keep
    campaign = load_campaign(spec, config)
    if not 0 <= case_id < campaign.spec.cases:
        raise ValueError(f"case {case_id}: the spec has cases 0-{campaign.spec.cases - 1}")
    try:
        flight = cases.fly_case(cases.make_task(campaign, case_id))
    finally:
        cases.run_mission = run
    return flight.row, captured["r"].info


def report_lines(row, info, after=0.0):
    """The printed report (see the module docstring); flown choices from
    ``after`` [s] on."""
    reps = info.get("obstacle_replans") or []
    unsettled = [r for r in reps if not r.get("root_matches_converged_hover")]
    out = [f"case {row['case_id']}: rotors {row['failed']} lost at {row['failure_time']:.2f} s "
           f"on {row['world']}; {row['mission_outcome']}"
           + (f", struck a {row['strike_with']} at {row['strike_time_s']:.2f} s"
              if row["strike"] else ""),
           f"obstacle replans: {len(reps)}, {sum(bool(r.get('success')) for r in reps)} found a "
           f"path; {len(unsettled)} from a root that was not the converged hover, "
           f"{sum(bool(r.get('success')) for r in unsettled)} of them found a path",
           "  time [s]  path  FLYs simulated  root = converged hover  waits tried, "
           "planned [s]"]
    for r in reps:
        settled = bool(r.get("root_matches_converged_hover"))
        waits = "" if "waits_tried" not in r else \
            f"  {r['waits_tried']:3d} {r.get('waits_s') or ''}"
        out.append(f"  {r['time']:8.2f}  {'yes' if r.get('success') else 'no ':>4}  "
                   f"{r.get('edges_simulated', 0):14d}  {str(settled):22s}{waits}".rstrip())
    if info.get("turns_seen") is not None:
        out.append(f"turning points seen (planner.mover_turns): {len(info['turns_seen'])}"
                   + "".join(f"; mover {r['mover']} at {r['at']} ({r['time']:.2f} s)"
                             for r in info["turns_seen"]))
    th = info.get("transition_hold")
    if th:
        out.append(f"transition hold point: {th['from']} -> {th['to']}, {th['flown']} flown, "
                   f"best {th['score_m']:+.3f} m (kept point {th['kept_score_m']:+.3f} m)")
    out.append("flown choices (time [s], kind, index, flown, clear, mover / static clearance "
               "[m], to):")
    for c in info.get("flown_choices") or []:
        if c["time"] >= after:
            out.append(f"  {c['time']:8.2f} {c['kind']:5s} {c['index']:2d} {c['flown']:2d} "
                       f"{str(c['clear']):5s} {c['moving_m'] if c['moving_m'] is not None else '-'}"
                       f" / {c['static_m']} {c['to']}"
                       + (" (emergency)" if c.get("emergency") else ""))
    return out


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("spec", help="the campaign spec (YAML)")
    ap.add_argument("case", type=int, help="the case id")
    ap.add_argument("--config", default=None, help="configuration overrides (YAML)")
    ap.add_argument("--after", type=float, default=0.0,
                    help="print the flown choices from this mission time on [s]")
    a = ap.parse_args(argv)
    try:
        row, info = fly(a.spec, a.case, a.config)
    except ValueError as e:  # a bad case id, spec or configuration file
        ap.error(str(e))
    print("\n".join(report_lines(row, info, a.after)))


if __name__ == "__main__":
    main()
