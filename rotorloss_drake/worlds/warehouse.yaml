# The paper's warehouse mission (issue 25): three ceiling-high racks 0.8 m
# deep and 6 m long form two aisles 2.2 m wide; the vehicle starts at the
# control station (1, 1), inspects five points along the aisles in order,
# and ends at the dock (11, 1).  Two forklifts (moving boxes, predicted as
# the disc about them) drive along the cross-aisles below and above the
# racks.  After a loss the vehicle returns to the station by default
# (rotorloss mission --on-loss).
# Boxes: centre [x, y] [m], full sizes [sx, sy] [m], yaw_deg [deg].
name: warehouse
bounds: [0.0, 12.0, 0.0, 12.0, 0.0, 6.0]
altitude: 3.0
start: [1.0, 1.0]
goal: [11.0, 1.0]
station: [1.0, 1.0]
pillars:
  - [10.8, 10.8, 0.4]
boxes:
  - {center: [2.5, 6.5], size: [0.8, 6.0]}
  - {center: [5.5, 6.5], size: [0.8, 6.0]}
  - {center: [8.5, 6.5], size: [0.8, 6.0]}
inspection:
  - [4.0, 4.5]
  - [4.0, 8.5]
  - [7.0, 8.5]
  - [7.0, 4.5]
  - [10.5, 6.5]
# Forklifts: boxes 1.2 m x 0.8 m (the long side along their travel), out and
# back along the cross-aisles below and above the racks.
moving_obstacles:
  - {size: [1.2, 0.8], speed: 0.5, waypoints: [[1.5, 2.4], [10.5, 2.4]]}
  - {size: [1.2, 0.8], speed: 0.4, waypoints: [[10.0, 10.4], [1.5, 10.4]]}
sensing_range: 3.0
