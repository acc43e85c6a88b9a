# Batch data for the best-value curves (Fig. 4) and the supervised tuners:
#   navtuner collect [collect=paper|paper7d|smoke] [collect.runs=N] [executor.n_jobs=K]
# For each parameter, each rho and each bin: `runs` uniform-density maze
# episodes with that bin held fixed (the other parameters at DV), recording the
# tuner observation every episode.tuner_period (2 s). Output: runs/<name>/.
name: collect
parameters: [max_depth, planner_frequency]
rhos: [0.75, 1.0, 1.25, 1.5]
runs: 10
seed_start: 0
obstacles: 200
timeout: null  # [s]; null = episode.timeout
bins: {}  # e.g. {max_depth: [1.5, 3.0, 4.5]}; a parameter not listed uses all its bins
episode_fn: navtuner_cli.learn.dataset:collect_episode
