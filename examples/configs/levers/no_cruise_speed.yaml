# Every mission-safety lever but the four-rotor cruise-speed limit (a per-lever ablation).
controller:
  position:
    cruise_speed: .inf
