# Reference rates for `navtuner reproduce --plan`, used only where this machine
# has measured nothing yet: every unit a study finishes records its own rates in
# <study>/reproduce.json, and those win. Seconds per unit:
#   collect@T, greedy@T, evaluate:WORLD@T: worker-seconds per episode (time limit T s)
#   dqn:SPACE@T: seconds per training rollout (2 actors and the learner)
#   supervised:ARCH: seconds per (epoch x collection episode) of samples
#   static@T: worker-seconds per static-search episode (time limit T s)
#   baselines: seconds per derived preset (reading a training's greedy episodes)
#   report: seconds per report
# Measured on a 2-core machine, 2026-12-17: collect@600, dqn:2d@600,
# dqn:7d@600 and greedy@600 by the paper scale's collect, dqn_2d_scratch and
# dqn_7d units (`navtuner reproduce --scale paper --only
# collect,dqn/dqn_2d_scratch,dqn/dqn_7d`, docs/results/history/paper-2026-12-17-three-units.json);
# the rest by `navtuner reproduce --scale quick` (docs/results/quick/reproduce.json).
# The smoke keys (@20, @30, @40) by --scale smoke on the same machine under
# load, where pool start-up dominates (its first unit also compiled the
# kernels, left out here).
rates:
  collect@600: 0.336
  collect@20: 2.0
  greedy@600: 0.399
  greedy@30: 2.0
  dqn:2d@600: 0.281
  dqn:7d@600: 0.465
  dqn:2d@30: 2.5
  dqn:7d@30: 2.5
  static@300: 0.343  # not measured yet: evaluate:maze@300's rate (fixed settings, maze, 300 s)
  static@20: 2.0  # not measured yet: as collect@20
  baselines: 1.0  # not measured yet: reading one training's greedy ledgers, about a second
  supervised:linear: 0.0007
  supervised:mlp: 0.00089
  supervised:cnn: 0.0057
  evaluate:maze@300: 0.343
  evaluate:campus@300: 0.240
  evaluate:sector@300: 0.247
  evaluate:office@300: 0.437
  evaluate:barn@100: 0.193  # DV, the mean of 50 BARN test runs (barn_dv10, docs/barn.md)
  evaluate:maze@40: 1.2
  evaluate:campus@40: 1.2
  evaluate:sector@40: 1.2
  evaluate:office@40: 1.2
  report: 12
