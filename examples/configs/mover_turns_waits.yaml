# Issue 21, session 19: the turning points seen (mover_turns.yaml) and waiting as an action in
# the replans (replan_waits.yaml) together (docs/planning.md, "Session 19").
planner:
  mover_turns: true
  replan_waits: [2.0, 4.0, 8.0]
