# DQN over library members: every 2 s it picks which member of a library (a family
# of strong fixed settings, `navtuner library build`) to apply, all seven values at
# once: one branch of K actions instead of seven branches of bins. Warm-started from
# the library's best single setting: the first 100 rollouts hold member 0 and label
# every decision with it (large-margin imitation steps), then RL; an evaluation
# episode starts on member 0 too. The trained model keeps its library.
#   navtuner train dqn tuner=dqn_library tuner.library=PATH/library.json
defaults:
  - dqn
  - _self_

name: dqn_library
space: library
init: warm
library: docs/results/family/library_k4.json
dqn:
  rollouts: 1000
  warm_rollouts: 100
