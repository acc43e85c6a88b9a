# The per-episode chooser (conf/tuner/chooser.yaml) trained with training seed 1:
#   navtuner library train-chooser LIBRARY --name chooser_s1 --seed 1
defaults:
  - chooser
  - _self_

name: chooser_s1
