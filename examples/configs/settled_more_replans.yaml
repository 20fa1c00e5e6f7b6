# Issue 21, session 17: the two no_path levers together - a held vehicle waits up to 12 s for the
# converged hover before it replans (planner.replan_unsettled_after), and up to 40 obstacle
# replans (planner.max_obstacle_replans; 12 by default).  docs/planning.md, "Session 17".
planner:
  replan_unsettled_after: 12.0
  max_obstacle_replans: 40
