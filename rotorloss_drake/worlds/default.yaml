# The paper's workspace (section VIII): 12 m x 12 m x 6 m, flight altitude 3 m,
# ceiling-high pillars of radius 1 m.  The field leaves narrow passages
# between the start (1, 1) and the goal (11, 11), like Figs. 20-21.
name: default
bounds: [0.0, 12.0, 0.0, 12.0, 0.0, 6.0]
altitude: 3.0
start: [1.0, 1.0]
goal: [11.0, 11.0]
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
