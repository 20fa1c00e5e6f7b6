# The random-mission study on the campaign engine (issues 21 and 24; docs/planning.md,
# "The random-mission study"): 300 whole missions, one random rotor lost at a random point
# of the route (2 s after take-off to its end), on the default pillar field and the two
# ten-pillar fields, each case with its own route seed (0-999), the oracle at the
# configuration's 0.1 s delay.  The per-lever ablations fly it with a configuration of
# examples/configs/levers/ (spec key `config`, or a copy of this file naming one).
#   rotorloss campaign examples/campaigns/static.yaml --out out/static --workers 2
#   python -m rotorloss_drake.campaign.tables out/static
cases: 300
seed: 0
mission: true
factors:
  failed: [[1], [2], [3], [4]]
  world: [default, field_a, field_b]
  route_seed: [0, 999]
  route_fraction: [0.0, 1.0]
