# Ablation of issue 21's out-of-sight movers: a mover leaving the sensing range is
# forgotten at once (the behaviour before the widening; docs/planning.md).
planner:
  remember_movers: false
