# Every mission-safety lever but the track-turned four-rotor heading (a per-lever ablation).
planner:
  track_yaw: false
