# A tiny collection that checks the pipeline (16 episodes of 20 s):
#   navtuner collect collect=smoke executor.n_jobs=2
name: collect_smoke
parameters: [max_depth, planner_frequency]
rhos: [0.75, 1.5]
runs: 2
seed_start: 0
obstacles: 200
timeout: 20.0
bins: {max_depth: [1.5, 3.0], planner_frequency: [0.25, 1.0]}
episode_fn: navtuner_cli.learn.dataset:collect_episode
