# @package _global_
# BARN (Perille et al., SSRR 2020; the BARN Challenge's 300 static worlds, MIT
# licence, Copyright (c) 2022 Zifan Xu: conf/world/data/barn/): world.index 0-299.
# Cylinders r = 0.075 m the robot only senses (the known map is empty), start
# (-2.25, 3.0) heading +y jittered by the seed (+-5 cm, +-3 deg), goal (-2.25, 13.0).
# BARN's run rules as this world's defaults (a later override still wins): success
# within 1 m of the goal, 100 s counted from when the robot has moved 0.1 m.
# docs/barn.md.
world:
  name: barn
  index: 0
  data: barn/barn_worlds.json.gz
  max_obstacles: 0
  resolution: 0.05
  start_jitter: 0.05
  yaw_jitter: 3.0
planner:
  goal_tolerance: 1.0
episode:
  timeout: 100.0
  clock_start_distance: 0.1
