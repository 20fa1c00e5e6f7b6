# Issue 21's no_path missions: every one of the mover study's 35 no_path rows (sessions 15-16)
# had used all planner.max_obstacle_replans (12) replans.  This lifts the count; the time held
# for movers stays bounded by planner.max_blocked_time (docs/planning.md, "Session 17").
planner:
  max_obstacle_replans: 40
