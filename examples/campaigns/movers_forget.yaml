# Ablation (issue 21): the mover study of movers.yaml (same seed, same factors, so the same
# case ids fly the same missions) with movers forgotten as soon as they leave the sensing
# range (examples/configs/forget_movers.yaml) instead of remembered and widened.
#   rotorloss campaign examples/campaigns/movers_forget.yaml --out out/movers_forget --cases ...
cases: 200
config: ../configs/forget_movers.yaml
seed: 13
mission: true
factors:
  failed: [[1], [2], [3], [4]]
  world: [default, field_a]
  route_seed: [0, 19]
  route_fraction: [0.0, 1.0]
  movers: [2, 4]
  mover_speed: [0.3, 1.0]
