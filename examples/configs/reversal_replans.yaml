# Issue 21, session 17: shuttles that may reverse (planner.mover_reversal: the mover study's
# shuttles reverse at the ends of their runs, which the constant-velocity prediction cannot
# see; cases 148, 159 struck at such a turn) with more obstacle replans (the reversal's cost
# was more no_path missions, and every no_path mission had used all 12).  docs/planning.md,
# "Session 17".
planner:
  mover_reversal: true
  max_obstacle_replans: 40
