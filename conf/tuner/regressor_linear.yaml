# Regressor with a linear trunk.
defaults:
  - regressor
  - _self_

name: regressor_linear
arch: linear
