# Branching Double-DQN tuner; greedy at evaluation. Base group of the dqn_* presets.
# space: 2d (d_LA, f_GP) | 7d; init: scratch | warm (best-value cloning first).
name: dqn
kind: dqn
arch: mlp
space: 2d
init: scratch
observation: egocircle  # egocircle | scan
model: ""  # empty = the newest runs/**/models/<name>/model.pt
hidden: [160, 128]  # the authors' trunk widths (REFERENCE section 4)
dqn:
  lr: 0.0005
  gamma: 0.99
  buffer_size: 6400
  batch_size: 128
  target_sync: 100
  learning_starts: 500
  train_every: 4  # decisions per gradient step: each transition is replayed ~32 times (batch 128)
  grad_clip: 10.0
  huber_delta: 1.0
  reward_scale: 0.01
  eps_start: 1.0
  eps_end: 0.05
  eps_decay_steps: 20000
  eps_schedule: linear  # linear | exponential
  rollouts: 1000
  warm_rollouts: 200
  checkpoint_every: 50
  actors: 2  # parallel rollout processes
  episode_timeout: 600.0  # training time limit [s]
  no_progress_timeout: 60.0  # training rollouts stuck this long end as `stuck` [s]
