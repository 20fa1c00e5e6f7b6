# Issue 21, session 19: the vehicle remembers where it has seen a mover turn back (two
# sightings one check apart with opposite velocities) and predicts a mover in range that heads
# for such a point on its line to turn there and come back - a shuttle between the ends it was
# seen at.  Ends not yet seen are not predicted (docs/planning.md, "Session 19").
planner:
  mover_turns: true
