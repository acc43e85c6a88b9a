# The best fixed parameters by Bayesian optimisation (optuna TPE):
#   navtuner tune-static [static.space=2d|7d] [static.trials=N] [static.seeds=N] ...
# Each trial runs one fixed setting (on the parameters' bins) on the same
# training seeds; its objective is the success rate, SPL breaking ties.
# per: level = one study per (world, obstacle fraction), world = one per world
# over all its levels. Obstacle placement and rho come from the obstacles group
# (obstacles=nonuniform, obstacles.rho=0.75). Output: runs/<name>/.
name: static
space: 2d
trials: 30
batch: 4
seeds: 40
seed_start: 20000  # searches use seeds 20000-29999: never the collection's or evaluation's
per: level
worlds: [maze]
levels: [1.0]
axes: {}  # extra sweep axes every trial runs over, e.g. {world.index: [1, 2, ...]} on BARN
sampler_seed: 0
startup: null  # random trials before TPE models the rest; null = min(10, trials // 3)
timeout: null  # [s]; null = episode.timeout
episode_fn: navtuner_cli.experiment.episode:run_episode
