# Issue 21, session 18: the three levers of session 17 together (docs/planning.md, "Session 17"
# and "Session 18"): shuttles that may reverse (planner.mover_reversal), replans from the
# converged hover (planner.replan_unsettled_after 12 s: the longest a held vehicle waits for it
# before it replans from wherever it is) and more obstacle replans (40).  Reversal alone turned
# goals into no_path missions; the converged-hover replans and the replan budget are what
# session 17 found to turn no_path missions into goals.
planner:
  mover_reversal: true
  replan_unsettled_after: 12.0
  max_obstacle_replans: 40
