# mode_7d: the dominant setting of the greedy policy trained in
# runs/reproduce_paper/train_dqn_7d_s2: held 66.7 % of the driven time over the
# 50 held-out greedy episodes of its snapshot at 4000 rollouts,
# held here for the whole episode by the fixed tuner.
# That training ships as tuner=dqn_7d (navtuner_cli/shipped/manifest.json), so this is
# the fixed setting the shipped 7D tuner holds most; the smoke sweep runs it beside it.
# Written by `navtuner mode-preset runs/reproduce_paper/train_dqn_7d_s2 --name mode_7d`.
defaults:
  - fixed
  - _self_

name: mode_7d
params:
  max_depth: 2.0
  planner_frequency: 1.0
  selection_cost_hysteresis: 0.7
  switching_blocking_period: 0.0
  selection_prefer_initial_plan: 0.5
  inflation_dist: 0.2
  feasibility_check_no_poses: 5
