# Classifier with a linear trunk.
defaults:
  - classifier
  - _self_

name: classifier_linear
arch: linear
