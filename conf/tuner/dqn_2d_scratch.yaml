# 2D DQN (d_LA, f_GP) trained from scratch for 1000 rollouts.
defaults:
  - dqn
  - _self_

name: dqn_2d_scratch
space: 2d
init: scratch
dqn:
  rollouts: 1000
