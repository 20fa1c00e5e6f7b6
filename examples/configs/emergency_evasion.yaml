# Issue 21's emergency lever (session 23) for a vehicle boxed in by movers: when
# none of the first planner.flown_candidates holds or evasions is clear in flight,
# fly up to 12 more candidates before taking the best (blocked_candidates.yaml);
# a four-rotor vehicle ranks them by the straight-move model at 1 m/s and flies
# them with its cruise limit raised from 0.4 to 1 m/s, as fast as the fastest
# shuttles (docs/planning.md, "Session 23": on the mover study's 200 ids 139/15/46
# against 141/16/43 at the default code, on the fresh seeds 39/2/8 against 40/0/9; off).
planner:
  flown_candidates_blocked: 12
  emergency_cruise_speed: 1.0
# The FLY library flown one by one, as the session-20 rows it is compared with were.
simulation:
  batch_size: 1
