# @package _global_
# A small grid that checks the whole pipeline in about a minute on 2 cores:
#   navtuner sweep experiment=smoke && navtuner report runs/smoke
# The fixed DV tuner in the training maze at 0, 50 and 100 % of 200 obstacles.
sweep:
  name: smoke
  axes:
    obstacles.fraction: [0.0, 0.5, 1.0]
  seeds: 4
episode:
  timeout: 200.0
