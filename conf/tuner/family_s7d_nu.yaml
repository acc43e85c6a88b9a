# Library candidate: the 48-trial 7D static search's pick in the non-uniform cell (docs/findings/static-search.md).
defaults:
  - fixed
  - _self_

name: family_s7d_nu
params:
  max_depth: 1.5
  planner_frequency: 0.125
  selection_cost_hysteresis: 1.4
  switching_blocking_period: 1.0
  selection_prefer_initial_plan: 0.0
  inflation_dist: 0.4
  feasibility_check_no_poses: 1
