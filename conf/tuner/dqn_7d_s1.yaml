# dqn_7d trained with training seed 1 (its rollouts' worlds, exploration and network
# initialisation): the study trains each headline DQN on several seeds, because one
# training's result says little about the next.
defaults:
  - dqn_7d
  - _self_

name: dqn_7d_s1
dqn:
  train_seed: 1
