name: default
axes: {}
seeds: 1
seed_start: 0
episode_fn: navtuner_cli.experiment.episode:run_episode
