# Issue 10: inflight_fdi.yaml's 600 cases with the same noisy sensors and the oracle
# detector: what the noise alone costs (docs/reliability.md).
#   rotorloss campaign examples/campaigns/inflight_fdi_oracle.yaml --out out/inflight_fdi_oracle
config: ../configs/oracle_noisy.yaml
cases: 600
seed: 2024
# One rotor lost: spin-up (4 s) and lambda ramp (3 s) after the detection (<= 0.2 s), then
# 2.8 s more, of which the last recovery.settle_window must be inside the 0.3 m band.
duration: 10.0
sampler: random
recovery:
  settle_window: 1.0
factors:
  failed: [[1], [2], [3], [4], [1, 3], [2, 4]]
  # The flight starts in trimmed cruise; the four-rotor controller starts braking toward
  # its own 0.4 m/s cruise limit, so the failure comes early (the state met is recorded).
  failure_time: [0.0, 0.3]
  speed: [0.0, 3.0]
  heading_deg: [0.0, 360.0]
  detection_delay: [0.05, 0.2]
  mass_scale: [0.9, 1.1]
  inertia_scale: [0.9, 1.1]
  thrust_coefficient_scale: [0.95, 1.05]
