# Supervised regressor (MSE on the normalised values, output snapped to the
# nearest bin). Base group of the regressor_* presets.
defaults:
  - classifier
  - _self_

name: regressor
kind: regressor
