# @package _global_
# Table I, f_GP row: uniform-density mazes with 200 obstacles, each spacing rho
# x each f_GP bin held fixed for the episode, 50 runs each (1000 episodes).
sweep:
  name: sensitivity_fgp
  axes:
    obstacles.rho: [0.75, 1.0, 1.25, 1.5]
    tuner.params.planner_frequency: [0.0625, 0.125, 0.25, 0.5, 1.0]
  seeds: 50
obstacles:
  placement: uniform
  count: 200
