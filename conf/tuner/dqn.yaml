# Branching Double-DQN tuner; greedy at evaluation. Base group of the dqn_* presets.
# space: 2d (d_LA, f_GP) | 7d | library (members of tuner.library);
# init: scratch | warm (best-value cloning first; for library: member 0).
name: dqn
kind: dqn
arch: mlp
space: 2d
init: scratch
observation: egocircle  # egocircle | scan
model: ""  # empty = the newest runs/**/models/<name>/model.pt
library: ""  # space library: the library.json whose members are the actions
hidden: [160, 128]  # the authors' trunk widths (REFERENCE section 4)
dqn:
  # Learner settings chosen on the known-answer problems (benchmarks/bench_learner.py,
  # docs/findings/learned-tuners.md); before them: lr 5e-4, buffer 6400 (the
  # authors'), one update per 4 decisions, reward scale 0.01.
  lr: 0.002
  gamma: 0.99
  buffer_size: 50000
  batch_size: 128
  target_sync: 100
  learning_starts: 500
  train_every: 2  # decisions per gradient step
  grad_clip: 10.0
  huber_delta: 1.0
  n_step: 1  # rewards summed per TD target
  reward_scale: 0.001  # +-1000 terminal rewards -> +-1 in the TD target, inside the Huber loss's quadratic zone
  eps_start: 1.0
  eps_end: 0.05
  eps_fraction: 0.5  # epsilon decays over this share of the rollouts budget
  eps_schedule: linear  # linear | exponential
  rollouts: 1000
  warm_rollouts: 200
  checkpoint_every: 50
  actors: 2  # parallel rollout processes
  episode_timeout: 600.0  # training time limit [s]
  no_progress_timeout: 60.0  # training rollouts stuck this long end as `stuck` [s]
  eval_every: 100  # rollouts between greedy snapshots (0: none); evaluated after training
  eval_episodes: 50  # held-out training-distribution episodes per snapshot
  eval_seed_start: 90000  # their seeds (training rollouts use seeds >= 2^30)
  world_indices: []  # worlds the training cycles through (BARN's training worlds); []: world.index
