# navtuner reproduce --scale quick: every stage at a fraction of the paper's
# counts, to see the whole study in well under an hour on 2 cores. Seed ranges
# as in paper.yaml.
description: every stage at reduced counts (well under an hour on 2 cores)
collect: [collect=paper, collect.runs=8]  # 8 runs x 4 rho x 15 bins = 480 episodes of 600 s
supervised: [tuner.supervised.epochs=20, tuner.supervised.patience=10]
dqn:
  dqn_2d_scratch: [tuner.dqn.rollouts=100, tuner.dqn.eval_every=50, tuner.dqn.eval_episodes=20]
  dqn_2d_warm: [tuner.dqn.rollouts=100, tuner.dqn.warm_rollouts=30, tuner.dqn.eval_every=50,
                tuner.dqn.eval_episodes=20]
  dqn_7d: &long [tuner.dqn.rollouts=200, tuner.dqn.eval_every=100, tuner.dqn.eval_episodes=20]
  dqn_2d_long: *long
  # The headline DQNs on two more training seeds each (conf/tuner/<preset>_s<k>.yaml).
  dqn_7d_s1: *long
  dqn_7d_s2: *long
  dqn_2d_long_s1: *long
  dqn_2d_long_s2: *long
baselines:  # fixed settings the study finds itself, evaluated as tuners
  # static searches on the training distribution (training maze, non-uniform, full level)
  static:
    static_7d: [static.space=7d, static.trials=24, static.startup=8, static.seeds=10,
                obstacles=nonuniform, world.layout=0, "static.levels=[1.0]", static.timeout=300]
    static_2d: [static.space=2d, static.trials=12, static.startup=4, static.seeds=10,
                obstacles=nonuniform, world.layout=0, "static.levels=[1.0]", static.timeout=300]
  modes: [dqn_7d, dqn_7d_s1, dqn_7d_s2]  # <preset>_mode: the setting its greedy policy holds longest
evaluation:
  overrides: [obstacles=test_types, episode.timeout=300]
  seed_start: 300000
  levels: [0.0, 0.25, 0.5, 0.75, 1.0]
  tuners: [fixed, oracle, classifier_linear, classifier_mlp, classifier_cnn, regressor_linear,
           regressor_mlp, regressor_cnn, dqn_2d_scratch, dqn_2d_warm, dqn_7d, dqn_2d_long,
           dqn_7d_s1, dqn_7d_s2, dqn_2d_long_s1, dqn_2d_long_s2]
  scenes:
    maze: {overrides: [world=maze, world.layout=0], seeds: 8}
    maze_layout1: {overrides: [world=maze, world.layout=1], seeds: 8}
    campus: {overrides: [world=campus], seeds: 4}
    sector: {overrides: [world=sector], seeds: 4}
    office: {overrides: [world=office], seeds: 4}
