# NavTuner root config. Every group has one option selected by default; the
# schema (navtuner_cli/config.py) validates keys and types.
defaults:
  - navtuner_schema
  - world: maze
  - obstacles: default
  - robot: kinematic
  - sensor: kinect
  - planner: egoteb
  - tuner: fixed
  - episode: default
  - executor: local
  - sweep: default
  - _self_

seed: 0
paths:
  runs_dir: runs
