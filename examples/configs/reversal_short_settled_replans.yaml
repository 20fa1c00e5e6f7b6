# Issue 21, session 18: the three levers of reversal_settled_replans.yaml, with the reversal
# predicted for 4.5 s ahead only (planner.mover_reversal_horizon = mover_hold_time +
# mover_time_tolerance, the window a held flight is checked over; the prediction is refreshed
# at every sensing check, so a reversal seen later is predicted from there).  Session 18 found
# the full 10 s reversal turning goals into no_path missions (docs/planning.md, "Session 18").
planner:
  mover_reversal: true
  mover_reversal_horizon: 4.5
  replan_unsettled_after: 12.0
  max_obstacle_replans: 40
