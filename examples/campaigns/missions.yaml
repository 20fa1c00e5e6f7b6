# The documented mission campaign (issue 8, docs/reliability.md): 200 whole missions
# (failure-aware route on four rotors, one rotor lost somewhere along it, switch, spin-up,
# replan, goal) on the default pillar field and field_a, counting strikes and reached goals.
#   rotorloss campaign examples/campaigns/missions.yaml --out out/missions --plot
cases: 200
seed: 7
mission: true
factors:
  failed: [[1], [2], [3], [4]]
  world: [default, field_a]
  # 20 planner seeds per world: each worker plans each route once (cached) and reuses it.
  route_seed: [0, 19]
  # Where along the route the rotor fails: 2 s after take-off (0) to the route's end (1).
  route_fraction: [0.0, 1.0]
