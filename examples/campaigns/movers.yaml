# The moving-obstacle mission study (issue 13, docs/planning.md "Moving obstacles"):
# 200 whole missions on the default pillar field and field_a, each with 2-4 random
# shuttles (radius 0.4 m, 0.3-1 m/s each) crossing the start-goal line, sensed only
# within the world's sensing_range (3 m), and one rotor lost somewhere along the route.
#   rotorloss campaign examples/campaigns/movers.yaml --out docs/studies/moving --workers 1
cases: 200
seed: 13
mission: true
factors:
  failed: [[1], [2], [3], [4]]
  world: [default, field_a]
  route_seed: [0, 19]
  route_fraction: [0.0, 1.0]
  movers: [2, 4]
  mover_speed: [0.3, 1.0]
