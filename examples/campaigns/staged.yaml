# The random-mission study's staged kind on the campaign engine (issues 22 and 24;
# docs/planning.md, "The random-mission study"): 100 missions on the default field that lose
# an opposing pair somewhere in the first 80 % of the route, then one of the other two
# rotors 10-30 s later, and hover and land.
#   rotorloss campaign examples/campaigns/staged.yaml --out out/staged --workers 2
cases: 100
seed: 0
mission: true
factors:
  failed: [[1, 3], [2, 4]]
  staged: [true]
  stage_delay: [10.0, 30.0]
  world: [default]
  route_seed: [0, 999]
  route_fraction: [0.0, 0.8]
