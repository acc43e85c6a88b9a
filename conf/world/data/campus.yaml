# Campus, ~36 m x 37 m: buildings (solid blocks) between walkways and open
# areas, inside a perimeter fence; random obstacles stand in twelve zones
# (lawns, plazas, walkways). Ten start and ten goal poses; the seed picks a
# start and then a goal at least goal_min_distance away.
name: campus
bounds: [-18.0, -18.5, 18.0, 18.5]
region_area: [-17.7, -18.2, 17.7, 18.2]
goal_rule: goals
goal_min_distance: 5.0
starts:
  - [-15.0, 7.0, 0.0]
  - [-7.0, 16.5, -1.571]
  - [7.0, 16.5, -1.571]
  - [16.0, 5.5, 3.142]
  - [-15.0, -5.5, 0.0]
  - [-1.0, -1.0, 1.571]
  - [8.5, 5.0, -1.571]
  - [-6.5, -12.5, 0.0]
  - [5.5, -16.5, 1.571]
  - [15.5, -7.0, 3.142]
goals:
  - [-10.0, 1.0, 0.0]
  - [2.5, 9.0, 0.0]
  - [-13.5, -5.0, 0.0]
  - [8.5, -1.0, 1.571]
  - [0.0, -8.0, 0.0]
  - [-7.0, -16.0, 1.571]
  - [14.0, -6.0, 3.142]
  - [-7.0, 11.0, -1.571]
  - [7.0, 12.0, -1.571]
  - [14.5, 5.5, 3.142]
zones:
  - [-4.5, 5.5, 4.5, 11.5]     # plaza
  - [-11.5, -3.0, -7.5, 8.5]   # west lawn
  - [-2.5, -3.5, 0.5, 4.5]     # central walkway
  - [6.5, -3.5, 10.5, 7.5]     # east walkway
  - [11.0, 3.5, 17.5, 7.5]     # north-east court
  - [-8.5, -17.5, -5.5, -8.5]  # south-west walkway
  - [3.5, -17.5, 7.5, -10.5]   # south-east walkway
  - [-8.5, -11.5, 7.5, -4.5]   # south quad
  - [-17.5, -7.5, -12.5, -3.5] # far-west lawn
  - [8.5, -9.5, 17.5, -4.5]    # east lawn
  - [-8.5, 9.5, -5.5, 17.5]    # north-west walkway
  - [5.5, 8.5, 8.5, 17.5]      # north-east walkway
walls:
  # perimeter fence
  - [-18.0, -18.5, 18.0, -18.2]
  - [-18.0, 18.2, 18.0, 18.5]
  - [-18.0, -18.5, -17.7, 18.5]
  - [17.7, -18.5, 18.0, 18.5]
  # buildings
  - [-17.7, 9.0, -9.0, 18.2]
  - [-5.0, 12.0, 5.0, 18.2]
  - [9.0, 8.0, 17.7, 18.2]
  - [-17.7, -3.0, -12.0, 5.0]
  - [-7.0, 0.0, -3.0, 5.0]
  - [1.0, -2.0, 6.0, 3.0]
  - [11.0, -4.0, 17.7, 3.0]
  - [-17.7, -18.2, -9.0, -8.0]
  - [-5.0, -18.2, 3.0, -12.0]
  - [8.0, -18.2, 17.7, -10.0]
  # fountain in the plaza
  - [-0.75, 8.25, 0.75, 9.75]
