"""Missions flown again at a later code, row by row against their first
flight: how many rows are identical, and the wall time of each flight
(docs/campaigns.md, "Mission wall time, the same missions flown again")::

    python -m rotorloss_drake.studies.reflown [--studies docs/studies]
"""

import argparse

import numpy as np

from .mover_study import rows_in

# (what, first flown, its results directory, the re-flights' directories,
# the row fields compared) under the studies directory.
SETS = (
    ("static, ids 0-11", "session 15", "static_s15", ("static_s19_check",),
     ("mission_outcome", "strike", "max_excursion_m", "final_error_m",
      "predicted_clearance_m", "transition_min_clearance_m", "route_time_s")),
    ("among movers, fresh seeds, 49 ids", "session 15", "moving_fresh_s15",
     ("moving_fresh_s19_default", "moving_fresh_s19_default_b"),
     ("mission_outcome", "strike", "strike_time_s", "max_excursion_m", "final_error_m",
      "min_clearance_moving_m", "obstacle_replans", "route_time_s",
      "predicted_clearance_m")),
)


def table_rows(studies="docs/studies"):
    """One Markdown table row per set of :data:`SETS`: rows identical (all
    the compared fields equal), wall median and 90th percentile [s] first
    -> again, and the ratio of the medians."""
    out = []
    for name, when, old, new, keys in SETS:
        first = rows_in(f"{studies}/{old}")
        again = rows_in([f"{studies}/{d}" for d in new])
        same = sum(all(first[i][k] == again[i][k] for k in keys) for i in again)
        wa = [first[i]["wall_s"] for i in again]
        wb = [again[i]["wall_s"] for i in again]
        out.append(f"| {name} | {when} | {same}/{len(again)} | {np.median(wa):.1f} → "
                   f"{np.median(wb):.1f} s | {np.percentile(wa, 90):.1f} → "
                   f"{np.percentile(wb, 90):.1f} s | {np.median(wb) / np.median(wa):.2f} |")
    return out


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--studies", default="docs/studies", help="the studies' directory")
    a = ap.parse_args(argv)
    try:
        print("\n".join(table_rows(a.studies)))
    except (OSError, ValueError, KeyError) as e:
        ap.error(str(e))


if __name__ == "__main__":
    main()
