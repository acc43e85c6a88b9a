# @package _global_
# Evaluation of the family tuners (the library members, the choosers, DV): the
# powered cells (training maze layout 0, 200 obstacles requested, uniform
# spacing rho 0.75 and non-uniform spacing), 1000 seeds each from 500000, which
# no other stage uses (family training 30000-30299; see
# conf/experiment/family_train.yaml for every stage's range). One sweep per tuner:
#   navtuner sweep experiment=family_eval tuner=chooser sweep.name=family_eval_chooser
sweep:
  name: family_eval
  axes:
    obstacles.placement: [uniform, nonuniform]
  seeds: 1000
  seed_start: 500000
world:
  layout: 0
obstacles:
  fraction: 1.0
  rho: 0.75
