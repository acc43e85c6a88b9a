#!/bin/bash
# One evaluation-like unit, for timing whole commands across versions:
# the maze with the test obstacle types and the 300 s limit, 5 obstacle levels x
# 12 fixed (d_LA, f_GP) pairs x SEEDS seeds (default 6: 360 episodes) on the
# local executor, in a fresh runs folder that is removed afterwards.
#   bash benchmarks/eval_unit.sh [SEEDS] [WORLD]
set -u
seeds=${1:-6}
world=${2:-maze}
runs=$(mktemp -d "${TMPDIR:-/tmp}/navtuner_eval_unit.XXXXXX")
trap 'rm -rf "$runs"' EXIT
navtuner sweep -q "paths.runs_dir=$runs" sweep.name=eval_unit tuner=fixed "world=$world" \
  obstacles=test_types episode.timeout=300 "sweep.seeds=$seeds" sweep.seed_start=300000 \
  'sweep.axes={obstacles.fraction: [0.0, 0.25, 0.5, 0.75, 1.0], tuner.params.max_depth: [1.0, 1.5, 2.0, 2.5, 3.0, 4.0], tuner.params.planner_frequency: [0.5, 1.0]}'
