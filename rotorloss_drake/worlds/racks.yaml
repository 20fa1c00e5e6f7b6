# Box obstacles (issue 25): two ceiling-high racks 0.8 m deep and 6 m long
# form an aisle 3.2 m wide across the diagonal from the start (1, 1) to the
# goal (11, 11), a third rack stands turned by 45 deg in the aisle, and two
# pillars.  Boxes: centre [x, y] [m], full sizes [sx, sy] [m] along their own
# axes, yaw_deg [deg] the turn of those axes about z (0: axis-aligned).
name: racks
bounds: [0.0, 12.0, 0.0, 12.0, 0.0, 6.0]
altitude: 3.0
start: [1.0, 1.0]
goal: [11.0, 11.0]
pillars:
  - [2.0, 9.5, 0.6]
  - [10.0, 2.5, 0.6]
boxes:
  - {center: [4.0, 6.0], size: [0.8, 6.0]}
  - {center: [8.0, 6.0], size: [0.8, 6.0]}
  - {center: [6.0, 6.0], size: [0.6, 2.0], yaw_deg: 45.0}
