# Classifier with a cnn trunk.
defaults:
  - classifier
  - _self_

name: classifier_cnn
arch: cnn
