# The detection study's noisy healthy flight on the campaign engine (issues 10 and 24;
# docs/control.md section 11): 60 one-minute flights without a loss, each braking from a
# trimmed start or cruising on at 0-1 m/s in any direction, each with its own noise seed.
# A case is recovered when no rotor is declared faulty (a false alarm) and it does not crash.
#   rotorloss campaign examples/campaigns/healthy_minutes.yaml --out out/healthy \
#       --detector residual --noise default --workers 2
cases: 60
seed: 10
duration: 60.0
factors:
  failed: [[]]
  failure_time: [0.0]
  cruise: [brake, steady]
  speed: [0.0, 1.0]
  heading_deg: [0.0, 360.0]
