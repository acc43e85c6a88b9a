# @package _global_
# Training problems of the family tuners (library building and chooser
# training): the powered cells (training maze layout 0, 200 obstacles requested,
# uniform spacing rho 0.75 and non-uniform spacing), 300 seeds each from 30000
# (disjoint from collection 0-2999, static searches 20000-20039, greedy curves
# 90000 onwards, powered 100000-100499, the study's evaluation 300000 onwards,
# BARN 400000 onwards and the family evaluation 500000 onwards). Every episode
# keeps its tuner observations (the collection's episode function), so a
# chooser can learn from the first one. One sweep per candidate setting:
#   navtuner sweep experiment=family_train tuner=family_mode_b sweep.name=family_train_mode_b
sweep:
  name: family_train
  axes:
    obstacles.placement: [uniform, nonuniform]
  seeds: 300
  seed_start: 30000
  episode_fn: navtuner_cli.learn.dataset:collect_episode
world:
  layout: 0
obstacles:
  fraction: 1.0
  rho: 0.75
