# @package _global_
# The study's evaluation grid (paper Fig. 5): every world x obstacle quantity
# 0, 25, 50, 75, 100 % of the world's maximum x tuner, 50 runs each, obstacles
# at non-uniform spacing (rho drawn per region), as in training.
# The oracle needs best_values.json (navtuner collect) and learned tuners their
# models (navtuner train ...); add them to the tuner axis, e.g.
#   'sweep.axes={tuner: [fixed, oracle, classifier_mlp, dqn_2d_warm, dqn_7d]}'
sweep:
  name: evaluation
  axes:
    world: [maze, campus, sector, office]
    obstacles.fraction: [0.0, 0.25, 0.5, 0.75, 1.0]
    tuner: [fixed, oracle]
  seeds: 50
obstacles:
  placement: nonuniform
episode:
  timeout: 300.0
