# Library candidate: the 48-trial 7D static search's pick at uniform rho 0.75 (docs/findings/static-search.md).
defaults:
  - fixed
  - _self_

name: family_s7d_u
params:
  max_depth: 2.5
  planner_frequency: 0.25
  selection_cost_hysteresis: 0.7
  switching_blocking_period: 4.0
  selection_prefer_initial_plan: 0.95
  inflation_dist: 0.1
  feasibility_check_no_poses: 2
