# @package _global_
# BARN's test protocol (docs/barn.md): the 50 test worlds 0, 6, ..., 294, 10 runs
# each (500 episodes), the run differing by the start pose's jitter drawn from its
# seed. Seeds 400000-400009: used by no other stage (the training worlds' runs take
# 410000 onwards). One sweep per tuner, then the BARN table (analysis/barn.py):
#   navtuner sweep experiment=barn tuner=fixed sweep.name=barn_dv
defaults:
  - override /world: barn
sweep:
  name: barn
  axes:
    world:
      index: [0, 6, 12, 18, 24, 30, 36, 42, 48, 54, 60, 66, 72, 78, 84, 90, 96, 102, 108, 114, 120, 126, 132, 138, 144, 150, 156, 162, 168, 174, 180, 186, 192, 198, 204, 210, 216, 222, 228, 234, 240, 246, 252, 258, 264, 270, 276, 282, 288, 294]
  seeds: 10
  seed_start: 400000
