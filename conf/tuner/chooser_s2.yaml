# The per-episode chooser (conf/tuner/chooser.yaml) trained with training seed 2:
#   navtuner library train-chooser LIBRARY --name chooser_s2 --seed 2
defaults:
  - chooser
  - _self_

name: chooser_s2
