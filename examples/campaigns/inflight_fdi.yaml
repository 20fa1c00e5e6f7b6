# Issue 10: the first 600 cases of inflight.yaml (same seed, same factors, so the same
# case ids fly the same losses) with noisy sensors and residual failure detection
# (docs/reliability.md, "Detection from measured signals").  The detection_delay factor
# is kept so that the other factors draw the same values; the residual detector ignores it.
#   rotorloss campaign examples/campaigns/inflight_fdi.yaml --out out/inflight_fdi
config: ../configs/residual_noisy.yaml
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
