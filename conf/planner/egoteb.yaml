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
costmap_inflation_radius: 0.5
costmap_cost_scaling: 10.0
unreachable_end_penalty: 5.0
static_in_egocircle: true
turn_lookahead: 0.3
turn_speed_floor: 0.2
footprint_padding: 0.02
footprint_model: point
# A newly sensed obstacle on the path replans at once only within this range [m];
# -1: d_LA, 0: never (the default: as in the paper, a path that sensing shows
# blocked waits for the periodic f_GP replan; see docs/findings/fixed-defaults.md, Table I).
blocked_replan_range: 0.0
recovery_after: 1.0
recovery_turn_rate: 0.75
recovery_speed: 0.1
# egoTEB-style local planner internals (navtuner_cli/nav/local_planner.py).
egocircle_points_per_bin: 3
gap_max_width: 1.5707963267948966
band_spacing: 0.15
max_band_poses: 40
optimisation_iterations: 6
max_step: 0.25
weight_time: 1.0
weight_obstacle: 50.0
weight_inflation: 1.0
weight_kinematics_nh: 2.0
selection_obst_cost_scale: 100.0
class_match_margin: 8
hash_cell: 0.25
