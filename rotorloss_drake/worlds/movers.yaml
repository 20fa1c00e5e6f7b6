# The default pillar field with two movers that cross the diagonal from the
# start (1, 1) to the goal (11, 11) - e.g. ground robots carrying racks in a
# warehouse (issue 13).  Each moves at constant speed along the closed
# polyline through its waypoints (starting at the first at t = 0, looping) and
# is known to the vehicle only while its surface is within sensing_range.
name: movers
bounds: [0.0, 12.0, 0.0, 12.0, 0.0, 6.0]
altitude: 3.0
start: [1.0, 1.0]
goal: [11.0, 11.0]
sensing_range: 3.0
pillars:
  - [3.0, 2.2, 1.0]
  - [2.2, 5.0, 1.0]
  - [5.6, 4.4, 1.0]
  - [4.4, 8.0, 1.0]
  - [8.2, 2.6, 1.0]
  - [7.8, 6.8, 1.0]
  - [6.4, 10.2, 1.0]
  - [10.2, 5.2, 1.0]
  - [9.6, 9.0, 1.0]
  - [1.6, 9.4, 1.0]
moving_obstacles:
  # Shuttles between (3.5, 6.0) and (8.0, 6.0)... see below for the crossing.
  - {radius: 0.4, speed: 0.5, waypoints: [[3.6, 6.2], [6.6, 6.2]]}
  - {radius: 0.4, speed: 0.4, waypoints: [[7.0, 3.8], [7.0, 8.6]]}
