# Issue 21, session 21: a replan from a root that is not the converged hover
# and finds no path does not count toward planner.max_obstacle_replans (12).
# A mission that never reaches the cap flies as before, so the lever is flown
# on the mover study's ids whose default row used all 12 (docs/planning.md,
# "Session 21").  batch_size 1 flies the FLY library one flight at a time, as
# the session-20 rows it is compared with were flown (batched, the library
# agrees to round-off).
planner:
  count_unsettled_failures: false
simulation:
  batch_size: 1
