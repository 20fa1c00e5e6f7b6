# Issue 21's shuttles that reverse: a mover in range may reverse at any instant, so it is
# predicted anywhere on its line of travel within speed x time of where it was seen, ahead
# or behind (docs/planning.md, "Shuttles that reverse"; off by default until measured on the
# mover study).
planner:
  mover_reversal: true
