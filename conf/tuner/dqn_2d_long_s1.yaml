# dqn_2d_long trained with training seed 1 (its rollouts' worlds, exploration and network
# initialisation): the study trains each headline DQN on several seeds, because one
# training's result says little about the next.
defaults:
  - dqn_2d_long
  - _self_

name: dqn_2d_long_s1
dqn:
  train_seed: 1
