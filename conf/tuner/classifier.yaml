# Supervised classifier over the bins (cross-entropy), one head per parameter.
# Base group of the classifier_* presets; pick the trunk with tuner.arch.
name: classifier
kind: classifier
arch: mlp
space: 2d
observation: egocircle  # egocircle | scan
model: ""  # empty = the newest runs/**/models/<name>/model.pt
hidden: [256, 128]
supervised:
  epochs: 60
  lr: 0.001
  optimizer: adam
  momentum: 0.9
  weight_decay: 0.0
  batch_size: 128
  val_fraction: 0.2
