# Issue 21's lever for a vehicle boxed in by movers: when none of the first
# planner.flown_candidates holds or evasions is clear in flight, fly up to 12 more
# candidates (next in the straight-move model's order) before taking the best
# (docs/planning.md, "Session 13"; off by default until measured on the mover study).
planner:
  flown_candidates_blocked: 12
