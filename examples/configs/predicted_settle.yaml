# Issue 21, session 22: a held vehicle that replans before its state is the
# converged hover (planner.replan_unsettled_after) plans from the converged
# hover its hold is predicted to reach - the hold flown ahead by the same
# closed loop for up to 6 s, the plan starting where the flown state matches
# (docs/planning.md, "Session 22").  The FLY library flown one by one, as the
# session-20 rows it is compared with were.
planner:
  settle_prediction_time: 6.0
simulation:
  batch_size: 1
