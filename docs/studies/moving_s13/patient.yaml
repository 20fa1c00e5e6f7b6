# A probe of docs/planning.md "Session 13: the mover study, flown on": more obstacle replans
# and blocked time than the defaults (12, 120 s), flown on case 105.
planner:
  max_obstacle_replans: 30
  max_blocked_time: 300.0
