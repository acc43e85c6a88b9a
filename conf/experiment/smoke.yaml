# @package _global_
# A tiny grid that checks the whole pipeline in about a minute:
#   navtuner sweep experiment=smoke
sweep:
  name: smoke
  axes:
    obstacles.fraction: [0.0, 0.5]
  seeds: 2
episode:
  timeout: 30.0
