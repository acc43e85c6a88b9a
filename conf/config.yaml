# NavTuner root config. Every group has one option selected by default; the
# schema (navtuner_cli/config.py) validates keys and types.
defaults:
  - navtuner_schema
  - obstacles: default
  - sensor: kinect
  - planner: egoteb
  - tuner: fixed
  - episode: default
  # After planner and episode: a robot or a world may set their values as its own
  # defaults (robot=jackal: its obstacle distance; world=barn: BARN's goal radius
  # and time limit).
  - robot: kinematic
  - world: maze
  - executor: local
  - sweep: default
  - collect: default
  - static: default
  - _self_
  # A preset of conf/experiment/ (`experiment=smoke`) patches anything above.
  - optional experiment: null

seed: 0
paths:
  runs_dir: runs
  # tuners with no file of their own (tuner.model / tuner.best_values, runs_dir) use
  # the ones shipped with the package (navtuner_cli/shipped/); reproduce sets false
  shipped: true
  study: ""  # set by `navtuner reproduce`: the id of the study its stages run in

# Hydra's own files (multirun only) stay inside the sweep's folder; the working
# directory does not change.
hydra:
  job:
    chdir: false
  run:
    dir: ${paths.runs_dir}/${sweep.name}/.hydra/run
  sweep:
    dir: ${paths.runs_dir}/${sweep.name}/.hydra
    subdir: ${hydra.job.num}
