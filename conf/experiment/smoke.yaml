# @package _global_
# The main job: a small paired comparison that checks the whole pipeline in under a
# minute on 2 cores (after the one-time kernel compile):
#   navtuner sweep experiment=smoke && navtuner report runs/smoke
# The fixed defaults (DV), the shipped 7D NavTuner (tuner=dqn_7d, trained by the
# paper-scale study) and the fixed setting that tuner holds most (tuner=mode_7d), on
# the same 4 problems of the training maze at 0, 100 and 200 obstacles: 36 episodes.
# DV finishes the empty maze, so a broken stack shows as failures here.
sweep:
  name: smoke
  axes:
    tuner: [fixed, dqn_7d, mode_7d]
    obstacles.fraction: [0.0, 0.5, 1.0]
  seeds: 4
episode:
  timeout: 200.0
