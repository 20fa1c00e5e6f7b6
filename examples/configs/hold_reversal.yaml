# Holds and evasions among movers checked as if every shuttle in range may
# reverse within 3 s (planner.hold_reversal_horizon, session 28; off by
# default): a hold is not taken in the lane just behind a shuttle.  3 s is
# planner.mover_hold_time, the longest a hold goes before it is decided again.
# Only the flown check of hold and evasion candidates reads it; resumes,
# replans and the route keep the constant-velocity prediction.
#   rotorloss campaign examples/campaigns/movers.yaml --config examples/configs/hold_reversal.yaml ...
planner:
  hold_reversal_horizon: 3.0
# The FLY library flown one by one, as the session-20 rows it is compared with were.
simulation:
  batch_size: 1
