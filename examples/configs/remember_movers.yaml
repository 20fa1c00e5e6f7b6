# Issue 21's out-of-sight movers: a mover that leaves the sensing range is remembered,
# widened at mover_unseen_growth x its last-seen speed (docs/planning.md, "Movers out of
# sight"; measured: more no_path, not fewer strikes, so it is off by default).
planner:
  remember_movers: true
  mover_unseen_growth: 1.0
