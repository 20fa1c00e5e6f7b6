# RRT_FLY with the certified delta (issue 26, docs/planning.md "The certified
# delta"): a FLY ends once the full closed-loop state is inside the certified
# region of attraction of its target's position loop, and delta is that
# region's extent in position.
#   rotorloss plan --failed 4 --config examples/configs/certified_delta.yaml
planner:
  delta: certified
