# 2D DQN warm-started: 200 rollouts cloning the best values, then 800 of RL.
defaults:
  - dqn
  - _self_

name: dqn_2d_warm
space: 2d
init: warm
dqn:
  rollouts: 1000
  warm_rollouts: 200
