# @package _global_
# The study's evaluation grid (paper Fig. 5): every world x obstacle quantity
# 0, 25, 50, 75, 100 % of the world's maximum x tuner, 50 runs each.
# Worlds other than maze and learned tuners need their configs and models;
# restrict an axis from the command line, e.g. 'sweep.axes.world=[maze]'.
sweep:
  name: evaluation
  axes:
    world: [maze, campus, sector, office]
    obstacles.fraction: [0.0, 0.25, 0.5, 0.75, 1.0]
    tuner: [fixed, oracle]
  seeds: 50
episode:
  timeout: 300.0
