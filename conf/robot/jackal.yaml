# @package _global_
# A Jackal-sized footprint for BARN (docs/barn.md): the Clearpath Jackal is
# 0.508 m x 0.430 m; the robot is modelled as a disc (simulator body, costmap
# inscribed radius, feasibility check), so the disc is the footprint's
# circumscribed circle, 0.33 m. Kinematics and speed limits stay the Turtlebot
# stack's (0.5 m/s): the local planner's settings are tuned for them.
# TEB's min_obstacle_dist counts from the robot centre (footprint_model: point):
# the Turtlebot's 0.21 m keeps 3.3 cm beyond its 0.177 m radius, and the Jackal
# keeps the same margin (0.363 m); with 0.21 m its bands skim obstacles that its
# feasibility check then refuses, and it stalls.
robot:
  mode: kinematic
  radius: 0.33
planner:
  min_obstacle_dist: 0.363
