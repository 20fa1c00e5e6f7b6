# Issue 21's emergency lever of session 23 (emergency_evasion.yaml) for a
# four-rotor vehicle only: when none of the first planner.flown_candidates
# holds or evasions is clear in flight, a vehicle with all four rotors flies
# 12 more candidates, ranked at 1 m/s and flown with its cruise limit raised
# from 0.4 to 1 m/s; a damaged vehicle chooses as at the default code
# (docs/planning.md, "Session 24").
planner:
  flown_candidates_blocked: 12
  emergency_cruise_speed: 1.0
  emergency_damaged: false
# The FLY library flown one by one, as the session-20 rows it is compared with were.
simulation:
  batch_size: 1
