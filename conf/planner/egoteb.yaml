# egoTEB planner: the 7 tunable parameters at their defaults (DV) and fixed settings.
max_depth: 3.0
planner_frequency: 1.0
selection_cost_hysteresis: 0.7
switching_blocking_period: 0.0
selection_prefer_initial_plan: 0.95
inflation_dist: 0.2
feasibility_check_no_poses: 5
min_obstacle_dist: 0.21
local_rate: 5.0
egocircle_bins: 512
goal_tolerance: 0.1
