# A tiny campaign (seconds): rotor 4 or rotors 2,4 lost while cruising.
#   rotorloss campaign examples/campaigns/tiny.yaml --out out/tiny --workers 2 --plot
cases: 6
seed: 1
duration: 4.0            # simulated seconds after the failure
sampler: random
factors:
  failed: [[4], [2, 4]]
  failure_time: [0.0, 0.3]
  speed: [0.0, 2.0]
  heading_deg: [0.0, 360.0]
  detection_delay: [0.05, 0.2]
