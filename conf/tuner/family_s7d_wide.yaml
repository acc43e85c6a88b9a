# Library candidate: the 7D static search at uniform rho 0.75 with 24 random trials first (docs/findings/static-search.md).
defaults:
  - fixed
  - _self_

name: family_s7d_wide
params:
  max_depth: 2.5
  planner_frequency: 0.25
  selection_cost_hysteresis: 0.7
  switching_blocking_period: 2.0
  selection_prefer_initial_plan: 0.95
  inflation_dist: 0.2
  feasibility_check_no_poses: 5
