# Fixed parameters: the planner's values (DV by default), optionally overridden
# per parameter, e.g. tuner.params.max_depth=2.0
name: fixed
kind: fixed
params: {}
