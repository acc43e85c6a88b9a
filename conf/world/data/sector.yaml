# Sector, ~27 m x 28 m: an open field of random obstacles (+-8.5 m x +-9.5 m)
# inside a walled room whose outer band is split into sectors by partitions.
# Seven poses on the band around the field; the goal is any other pose.
name: sector
bounds: [-13.5, -14.0, 13.5, 14.0]
region_area: [-8.5, -9.5, 8.5, 9.5]
goal_rule: other
starts:
  - [-10.5, 10.5, -0.785]
  - [-10.5, 0.0, 0.0]
  - [-10.5, -10.5, 0.785]
  - [10.5, -10.5, 2.356]
  - [10.5, 0.0, 3.142]
  - [10.5, 10.5, -2.356]
  - [0.0, -11.5, 1.571]
zones:
  - [-8.5, -9.5, 8.5, 9.5]
walls:
  # outer walls
  - [-13.5, -14.0, 13.5, -13.7]
  - [-13.5, 13.7, 13.5, 14.0]
  - [-13.5, -14.0, -13.2, 14.0]
  - [13.2, -14.0, 13.5, 14.0]
  # partitions from the outer walls to the field: each pose sits in its own
  # sector, so every path between two poses crosses the obstacle field
  - [-13.2, 5.0, -8.7, 5.3]
  - [-13.2, -5.3, -8.7, -5.0]
  - [8.7, 5.0, 13.2, 5.3]
  - [8.7, -5.3, 13.2, -5.0]
  - [-5.3, 9.7, -5.0, 13.7]
  - [5.0, 9.7, 5.3, 13.7]
  - [-5.3, -13.7, -5.0, -9.7]
  - [5.0, -13.7, 5.3, -9.7]
