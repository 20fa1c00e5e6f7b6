# A ten-pillar random field for the mission study (random_field(10, default_rng(11)) on the default world's bounds, start and goal).
name: field_a
bounds: [0.0, 12.0, 0.0, 12.0, 0.0, 6.0]
altitude: 3.0
start: [1.0, 1.0]
goal: [11.0, 11.0]
pillars:
  - [2.286, 5.993, 1.0]
  - [7.015, 1.287, 1.0]
  - [2.479, 10.282, 1.0]
  - [10.483, 7.219, 1.0]
  - [4.69, 6.114, 1.0]
  - [7.628, 3.753, 1.0]
  - [2.38, 8.88, 1.0]
  - [7.704, 6.124, 1.0]
  - [9.167, 6.491, 1.0]
  - [10.809, 3.045, 1.0]
