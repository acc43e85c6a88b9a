world:
  name: maze
  layout: 0
  size: 20.0
  block: 0.5
  maze_cells: 7
  holes: null
  max_obstacles: 200
  data: ''
  resolution: 0.05
obstacles:
  count: null
  fraction: 1.0
  rho: 1.0
  placement: nonuniform
  regions: 5
  types:
  - cylinder_r015
  strict: false
  max_tries: 20000
  clearance: 0.5
robot:
  mode: kinematic
  radius: 0.177
  height: 0.4
  max_v: 0.5
  min_v: -0.1
  max_w: 1.5
  acc_v: 1.0
  acc_w: 3.0
  dt: 0.02
  sensor_height: 0.3
  wheel_radius: 0.035
  wheel_separation: 0.23
  mass: 6.3
sensor:
  fov_deg: 60.0
  rays: 128
  range_min: 0.05
  range_max: 5.5
  clip: 8.0
  raycast: compiled
planner:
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
  costmap_inflation_radius: 0.5
  costmap_cost_scaling: 10.0
  unreachable_end_penalty: 5.0
  static_in_egocircle: true
  turn_lookahead: 0.3
  turn_speed_floor: 0.2
  footprint_padding: 0.02
  footprint_model: point
  blocked_replan_range: 0.0
  recovery_after: 1.0
  recovery_turn_rate: 0.75
  recovery_speed: 0.1
tuner:
  name: dqn_2d_long_s2
  kind: dqn
  arch: mlp
  space: 2d
  init: scratch
  model: /work/study/runs/reproduce_paper/train_dqn_2d_long_s2/models/dqn_2d_long_s2/snapshots/model_r001200.pt
  best_values: ''
  observation: egocircle
  params: {}
  hidden:
  - 160
  - 128
  supervised:
    epochs: 60
    lr: 0.001
    optimizer: adam
    momentum: 0.9
    weight_decay: 0.0
    batch_size: 128
    val_fraction: 0.2
    patience: null
    min_delta: 0.0
  dqn:
    lr: 0.002
    gamma: 0.99
    buffer_size: 50000
    batch_size: 128
    target_sync: 100
    learning_starts: 500
    train_every: 2
    grad_clip: 10.0
    huber_delta: 1.0
    n_step: 1
    reward_scale: 0.001
    eps_start: 1.0
    eps_end: 0.05
    eps_fraction: 0.5
    eps_schedule: linear
    rollouts: 4000
    warm_rollouts: 200
    checkpoint_every: 50
    actors: 2
    episode_timeout: 600.0
    no_progress_timeout: 60.0
    eval_every: 400
    eval_episodes: 50
    eval_seed_start: 90000
    train_seed: 2
episode:
  timeout: 600.0
  tuner_period: 2.0
  no_progress_timeout: 60.0
  record_trace: true
seed: 2
executor:
  kind: local
  n_jobs: 0
  backend: loky
  address: ''
  connect_timeout: 10.0
sweep:
  name: greedy_r001200
  axes: {}
  seeds: 50
  seed_start: 90000
  episode_fn: navtuner_cli.experiment.episode:run_episode
paths:
  runs_dir: /work/study/runs/reproduce_paper
  shipped: false
  study: paper-411e559943b9
collect:
  name: collect
  parameters:
  - max_depth
  - planner_frequency
  rhos:
  - 0.75
  - 1.0
  - 1.25
  - 1.5
  runs: 10
  seed_start: 0
  obstacles: 200
  timeout: null
  bins: {}
  episode_fn: navtuner_cli.learn.dataset:collect_episode
static:
  name: static
  space: 2d
  trials: 30
  batch: 4
  seeds: 40
  seed_start: 20000
  per: level
  worlds:
  - maze
  levels:
  - 1.0
  sampler_seed: 0
  startup: null
  timeout: null
  episode_fn: navtuner_cli.experiment.episode:run_episode
