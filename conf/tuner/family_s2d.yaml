# Library candidate: the 2D static search's pick, the same in both maze cells (docs/findings/static-search.md).
defaults:
  - fixed
  - _self_

name: family_s2d
params:
  max_depth: 1.5
  planner_frequency: 0.0625
