# Issue 21, session 19: the levers of reversal_short_settled_replans.yaml (shuttles that may
# reverse, predicted 4.5 s ahead; replans from the converged hover; 40 replans) with waiting as
# an action in the replans (replan_waits.yaml): a plan that waits leans on the prediction's far
# end, which the reversal keeps conservative behind a shuttle (docs/planning.md, "Session 19").
planner:
  mover_reversal: true
  mover_reversal_horizon: 4.5
  replan_unsettled_after: 12.0
  max_obstacle_replans: 40
  replan_waits: [2.0, 4.0, 8.0]
