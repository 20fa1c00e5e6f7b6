# Issue 21, session 19: waiting as an action in the obstacle replans among movers.  An
# extension of the time-aware RRT_FLY that a predicted mover blocks (and no pillar or wall) is
# tried again after a wait at its parent of 2, 4 or 8 s; the wait and the flight after it are
# checked at their own times, and the vehicle flies the wait: it holds at that waypoint until
# the planned time (docs/planning.md, "Session 19").
planner:
  replan_waits: [2.0, 4.0, 8.0]
