# The same single-coordinate sweeps for all seven parameters (labels of the 7D
# tuners): 50 runs x 4 rho x 40 bins = 8000 episodes, 600 s timeout.
name: collect_paper7d
parameters:
  - max_depth
  - planner_frequency
  - selection_cost_hysteresis
  - switching_blocking_period
  - selection_prefer_initial_plan
  - inflation_dist
  - feasibility_check_no_poses
rhos: [0.75, 1.0, 1.25, 1.5]
runs: 50
seed_start: 0
obstacles: 200
timeout: 600.0
bins: {}
episode_fn: navtuner_cli.learn.dataset:collect_episode
