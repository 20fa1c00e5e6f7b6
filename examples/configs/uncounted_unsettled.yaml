# Issue 21, session 21: a replan from a root that is not the converged hover
# and finds no path does not count toward planner.max_obstacle_replans (12).
# A mission that never reaches the cap flies as before, so the lever is flown
# on the mover study's ids whose default row used all 12 (docs/planning.md,
# "Session 21").
planner:
  count_unsettled_failures: false
