# The per-episode chooser: holds library member 0 (the best single setting) for
# the first 2 s, then the member its trained model picks from the egocircle it
# sees there (navtuner_cli.learn.chooser). Train it with
#   navtuner library train-chooser LIBRARY --name chooser --seed 0
# (the model file holds its library: runs/**/models/chooser/model.pt).
name: chooser
kind: chooser
arch: mlp
observation: egocircle
