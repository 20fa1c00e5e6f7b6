# The partial-loss sweep on the campaign engine (issues 22 and 24; docs/control.md section 11):
# each rotor drops to an effectiveness h of 0, 0.05, ..., 0.95 at 1 s into a hover and the
# flight goes on 7 s; a grid of 4 x 20 cases.  Fly it with the residual detector on noisy
# sensors and with the oracle:
#   rotorloss campaign examples/campaigns/partial_sweep.yaml --out out/sweep_residual \
#       --detector residual --noise default
#   rotorloss campaign examples/campaigns/partial_sweep.yaml --out out/sweep_oracle
#   python -m rotorloss_drake.campaign.tables out/sweep_residual
cases: 80
seed: 20
duration: 7.0
sampler: grid
grid_levels: 20
factors:
  failed: [[1], [2], [3], [4]]
  failure_time: [1.0]
  health: [0.0, 0.95]
