# Issue 21, session 24: the swing library also flies each single-rotor loss
# while braking (the set-point at the vehicle), and a loss's swing is
# predicted between the cruise and the braking swing by the along-track
# deceleration (docs/planning.md, "Session 24: braking swings").  The static
# study's strikes 22, 147 and 206 were braking into a waypoint.
planner:
  brake_swings: true
# The FLY library flown one by one, as the rows it is compared with were.
simulation:
  batch_size: 1
