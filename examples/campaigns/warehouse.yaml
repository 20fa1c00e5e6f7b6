# The warehouse mission campaign (issue 25, docs/reliability.md "The warehouse"):
# whole missions on worlds/warehouse.yaml - the inspection route among the racks
# and the two forklifts - with one rotor or two opposing rotors lost somewhere
# along the route, and each after-loss choice (return to the station, go on to
# the goal, finish the route, land).
#   rotorloss campaign examples/campaigns/warehouse.yaml --out out/warehouse --workers 2
cases: 200
seed: 25
mission: true
factors:
  failed: [[1], [2], [3], [4], [1, 3], [2, 4]]
  world: [warehouse]
  route_seed: [0, 19]
  route_fraction: [0.0, 1.0]
  on_loss: [station, goal, continue, land]
