# Regressor with a mlp trunk.
defaults:
  - regressor
  - _self_

name: regressor_mlp
arch: mlp
