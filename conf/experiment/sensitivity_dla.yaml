# @package _global_
# Table I, d_LA row: uniform-density mazes with 200 obstacles, each spacing rho
# x each d_LA bin held fixed for the episode, 50 runs each (2000 episodes).
sweep:
  name: sensitivity_dla
  axes:
    obstacles.rho: [0.75, 1.0, 1.25, 1.5]
    tuner.params.max_depth: [1.0, 1.5, 2.0, 2.5, 3.0, 3.5, 4.0, 4.5, 5.0, 5.5]
  seeds: 50
obstacles:
  placement: uniform
  count: 200
