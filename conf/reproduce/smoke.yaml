# navtuner reproduce --scale smoke: tiny counts that run every stage end to end
# in a few minutes (its numbers mean nothing). Seed ranges as in paper.yaml.
description: tiny counts that check every stage end to end
collect: [collect=smoke]  # 2 runs x 2 rho x 4 bins = 16 episodes of 20 s
supervised: [tuner.supervised.epochs=2]
dqn:
  dqn_2d_scratch: &tiny [tuner.dqn.rollouts=4, tuner.dqn.checkpoint_every=2, tuner.dqn.eval_every=2,
                         tuner.dqn.eval_episodes=2, tuner.dqn.episode_timeout=30, tuner.dqn.learning_starts=8]
  dqn_2d_warm: [tuner.dqn.rollouts=4, tuner.dqn.warm_rollouts=2, tuner.dqn.checkpoint_every=2,
                tuner.dqn.eval_every=2, tuner.dqn.eval_episodes=2, tuner.dqn.episode_timeout=30,
                tuner.dqn.learning_starts=8]
  dqn_7d: *tiny
  dqn_2d_long: *tiny
  dqn_7d_s1: *tiny
  dqn_7d_s2: *tiny
  dqn_2d_long_s1: *tiny
  dqn_2d_long_s2: *tiny
baselines:  # fixed settings the study finds itself, evaluated as tuners
  static:  # static searches on the training distribution (tiny: 3 trials x 2 seeds)
    static_7d: [static.space=7d, static.trials=3, static.startup=2, static.seeds=2, static.batch=3,
                obstacles=nonuniform, world.layout=0, "static.levels=[1.0]", static.timeout=20]
    static_2d: [static.space=2d, static.trials=3, static.startup=2, static.seeds=2, static.batch=3,
                obstacles=nonuniform, world.layout=0, "static.levels=[1.0]", static.timeout=20]
  modes: [dqn_7d, dqn_7d_s1, dqn_7d_s2]  # <preset>_mode: the setting its greedy policy holds longest
evaluation:
  overrides: [obstacles=test_types, episode.timeout=300]  # the paper's limit: DV finishes the empty scenes (44-115 s)
  seed_start: 300000
  levels: [0.0, 1.0]
  tuners: [fixed, oracle, classifier_linear, classifier_mlp, classifier_cnn, regressor_linear,
           regressor_mlp, regressor_cnn, dqn_2d_scratch, dqn_2d_warm, dqn_7d, dqn_2d_long,
           dqn_7d_s1, dqn_7d_s2, dqn_2d_long_s1, dqn_2d_long_s2]
  scenes:
    maze: {overrides: [world=maze, world.layout=0], seeds: 1}
    maze_layout1: {overrides: [world=maze, world.layout=1], seeds: 1}
    campus: {overrides: [world=campus], seeds: 1}
    sector: {overrides: [world=sector], seeds: 1}
    office: {overrides: [world=office], seeds: 1}
