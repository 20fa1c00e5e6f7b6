# Every mission-safety lever of docs/planning.md off (the behaviour before them), for the
# random-mission study's "before" run: no cruise-speed limit, the four-rotor loop's former
# attitude weights, the fixed heading, a route planned without failure-aware tiers and with
# one candidate, hold points that ignore the walls, no landing guidance.
controller:
  position:
    cruise_speed: .inf
    land_accel_xy: 0.0
  nominal:
    Q: [100.0, 100.0, 4.0, 1.0, 1.0, 0.5]
planner:
  track_yaw: false
  failure_aware_route: false
  hold_from_walls: false
  route_candidates: 1
