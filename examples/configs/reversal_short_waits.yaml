# Issue 21, session 19: the levers of reversal_short_settled_replans.yaml (shuttles that may
# reverse, predicted 4.5 s ahead; replans from the converged hover; 40 replans) with waiting as
# an action in the replans (replan_waits.yaml).  Session 18 found every replan of the
# reversal lever finding a path that the next sensing blocked again; a plan that may wait for a
# mover to pass is the lever that pointed at (docs/planning.md, "Session 19").
planner:
  mover_reversal: true
  mover_reversal_horizon: 4.5
  replan_unsettled_after: 12.0
  max_obstacle_replans: 40
  replan_waits: [2.0, 4.0, 8.0]
