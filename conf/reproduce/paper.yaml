# navtuner reproduce --scale paper: the study at the paper's counts.
# Seeds: collection 0-49; greedy learning-curve episodes 90000-90049; DQN
# training rollouts >= 2^30; evaluation from evaluation.seed_start (300000),
# so no evaluated problem is one a tuner was trained, collected or searched on.
description: the paper's counts (3000 collect runs, 1000 / 4000 rollouts, the headline DQNs on 3 training seeds, >= 200 / 50 seeds per cell)
collect: [collect=paper]  # 50 runs x 4 rho x (10 d_LA + 5 f_GP bins) = 3000 episodes of 600 s
# the six presets at their defaults (at most 60 epochs, best validation epoch kept), stopped
# 10 epochs after the last validation-loss gain (docs/findings/learned-tuners.md: "Supervised tuners, early stopping")
supervised: [tuner.supervised.patience=10]
dqn:  # preset -> overrides; each is trained, then its greedy snapshots are evaluated
  dqn_2d_scratch: []  # 1000 rollouts
  dqn_2d_warm: []  # 1000 rollouts, the first 200 cloning the best values
  dqn_7d: []  # 4000 rollouts
  dqn_2d_long: []  # 4000 rollouts: the 2D NavTuner of the paper's Fig. 8
  # The headline DQNs on two more training seeds each (conf/tuner/<preset>_s<k>.yaml):
  # a learned tuner's result is a distribution over its trainings.
  dqn_7d_s1: []
  dqn_7d_s2: []
  dqn_2d_long_s1: []
  dqn_2d_long_s2: []
baselines:  # fixed settings the study finds itself, evaluated as tuners
  # static searches on the training distribution (training maze, non-uniform obstacles
  # at full level, seeds 20000-20039, the evaluation's 300 s limit): optuna TPE, DV as
  # the first trial; 7D: 150 trials, the first 30 random; 2D: 50 trials over its 50 pairs
  static:
    static_7d: [static.space=7d, static.trials=150, static.startup=30, static.seeds=40,
                obstacles=nonuniform, world.layout=0, "static.levels=[1.0]", static.timeout=300]
    static_2d: [static.space=2d, static.trials=50, static.startup=10, static.seeds=40,
                obstacles=nonuniform, world.layout=0, "static.levels=[1.0]", static.timeout=300]
  modes: [dqn_7d, dqn_7d_s1, dqn_7d_s2]  # <preset>_mode: the setting its greedy policy holds longest
evaluation:
  overrides: [obstacles=test_types, episode.timeout=300]
  seed_start: 300000
  levels: [0.0, 0.25, 0.5, 0.75, 1.0]
  tuners: [fixed, oracle, classifier_linear, classifier_mlp, classifier_cnn, regressor_linear,
           regressor_mlp, regressor_cnn, dqn_2d_scratch, dqn_2d_warm, dqn_7d, dqn_2d_long,
           dqn_7d_s1, dqn_7d_s2, dqn_2d_long_s1, dqn_2d_long_s2]
  scenes:  # sweep name suffix -> world overrides and paired seeds per cell
    maze: {overrides: [world=maze, world.layout=0], seeds: 200}
    maze_layout1: {overrides: [world=maze, world.layout=1], seeds: 200}
    campus: {overrides: [world=campus], seeds: 50}
    sector: {overrides: [world=sector], seeds: 50}
    office: {overrides: [world=office], seeds: 50}
