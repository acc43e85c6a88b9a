# No grid: set sweep.axes and sweep.seeds, or pick a grid with experiment=PRESET.
name: default
axes: {}
seeds: 1
seed_start: 0
episode_fn: navtuner_cli.experiment.episode:run_episode
