# Classifier with a mlp trunk.
defaults:
  - classifier
  - _self_

name: classifier_mlp
arch: mlp
