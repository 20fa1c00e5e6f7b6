# Issue 21's study on fields and mover patterns not used for tuning (session 13): the
# mover study's factors (examples/campaigns/movers.yaml) with a campaign seed and a pillar
# field drawn from seeds never looked at before (20261222: the day it was made), and
# field_b, which no mover study has flown.  Reported as it comes out (docs/planning.md).
#   rotorloss campaign examples/campaigns/movers_fresh.yaml --out docs/studies/moving_fresh --workers 2
cases: 200
seed: 20261222
mission: true
factors:
  failed: [[1], [2], [3], [4]]
  world: [worlds/field_20261222.yaml, field_b]
  route_seed: [0, 19]
  route_fraction: [0.0, 1.0]
  movers: [2, 4]
  mover_speed: [0.3, 1.0]
