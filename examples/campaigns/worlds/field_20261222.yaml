# A ten-pillar field never used for tuning (issue 21's fresh-seed study, session 13):
# random_field(10, default_rng(20261222)) on the default world's bounds, start and goal.
name: field_20261222
bounds: [0.0, 12.0, 0.0, 12.0, 0.0, 6.0]
altitude: 3.0
start: [1.0, 1.0]
goal: [11.0, 11.0]
pillars:
  - [5.915, 6.789, 1.0]
  - [1.403, 9.3, 1.0]
  - [5.653, 3.049, 1.0]
  - [4.686, 9.812, 1.0]
  - [7.126, 8.679, 1.0]
  - [9.516, 5.847, 1.0]
  - [10.595, 5.649, 1.0]
  - [2.895, 3.761, 1.0]
  - [2.362, 7.683, 1.0]
  - [10.854, 4.9, 1.0]
