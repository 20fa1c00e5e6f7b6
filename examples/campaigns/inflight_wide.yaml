# Issue 22's second campaign: losses during a *steady* cruise of up to 3 m/s (the four-rotor
# loop flies on at the case's speed and holds where the loss is detected), on a vehicle the
# controllers know less well (+-15 % mass and inertia, +-7 % thrust coefficient), with a
# body-rate kick at the start of the cruise, noisy sensors and the residual detector deciding
# the loss from measured signals (docs/reliability.md, "A second campaign").  Its seed was
# not used for any tuning.
#   rotorloss campaign examples/campaigns/inflight_wide.yaml --out out/inflight_wide --workers 2
config: ../configs/residual_noisy.yaml
cases: 2000
seed: 8612
duration: 10.0
sampler: random
recovery:
  settle_window: 1.0
factors:
  failed: [[1], [2], [3], [4], [1, 3], [2, 4]]
  cruise: [steady]
  # Cruising this long before the loss [s]; the kick (below) is applied at the start.
  failure_time: [0.3, 4.0]
  speed: [0.0, 3.0]
  heading_deg: [0.0, 360.0]
  mass_scale: [0.85, 1.15]
  inertia_scale: [0.85, 1.15]
  thrust_coefficient_scale: [0.93, 1.07]
  body_rate: [0.0, 1.0]
