# Library candidate: mode B, the setting the 7D DQN's greedy policy held longest (docs/findings/learned-tuners.md, powered_fixed_7d_modeB), held fixed.
defaults:
  - fixed
  - _self_

name: family_mode_b
params:
  planner_frequency: 0.125
  selection_cost_hysteresis: 0.35
  selection_prefer_initial_plan: 0.25
  inflation_dist: 0.4
  feasibility_check_no_poses: 2
