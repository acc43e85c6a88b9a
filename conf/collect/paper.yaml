# REFERENCE section 5: 50 runs x 4 rho x (10 d_LA + 5 f_GP bins) = 3000 episodes,
# 600 s training timeout.
name: collect_paper
parameters: [max_depth, planner_frequency]
rhos: [0.75, 1.0, 1.25, 1.5]
runs: 50
seed_start: 0
obstacles: 200
timeout: 600.0
bins: {}
episode_fn: navtuner_cli.learn.dataset:collect_episode
