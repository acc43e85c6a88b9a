# Regressor with a cnn trunk.
defaults:
  - regressor
  - _self_

name: regressor_cnn
arch: cnn
