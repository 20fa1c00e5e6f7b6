# A ten-pillar random field for the mission study (random_field(10, default_rng(12)) on the default world's bounds, start and goal).
name: field_b
bounds: [0.0, 12.0, 0.0, 12.0, 0.0, 6.0]
altitude: 3.0
start: [1.0, 1.0]
goal: [11.0, 11.0]
pillars:
  - [3.508, 10.468, 1.0]
  - [2.893, 2.793, 1.0]
  - [4.499, 3.305, 1.0]
  - [7.704, 2.151, 1.0]
  - [1.028, 6.415, 1.0]
  - [2.069, 3.58, 1.0]
  - [5.169, 5.536, 1.0]
  - [5.681, 10.275, 1.0]
  - [3.588, 2.879, 1.0]
  - [7.705, 10.466, 1.0]
