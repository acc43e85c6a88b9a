"""The whole study, staged and resumable: `navtuner reproduce --scale smoke|quick|paper`.

A scale (conf/reproduce/<scale>.yaml) lists what each stage does; every stage
calls the functions its sub-command calls, with `paths.runs_dir` set to the
study's folder, so the study is self-contained and its tuners find only its
own models and best values:

    <out>/<collect.name>/...              1. collect: ledgers, dataset.npz, best_values.json
    <out>/<collect.name>/models/<preset>  2. the six supervised tuners
    <out>/train_<preset>/...              3. DQN trainings and their greedy curves
    <out>/eval_<scene>/...                4. one evaluation sweep per scene (all tuners, same seeds)
    <out>/report/                         5. navtuner report over the whole folder
    <out>/reproduce.json                  the study's state: scale, finished units, their wall times

A unit (one collection, one training, one scene's sweep) is recorded in
reproduce.json when it finishes; a rerun skips it. An interrupted unit resumes
from its own checkpoints (ledgers, DQN checkpoints). The wall times recorded
there are this machine's rates, from which `--plan` projects any scale.

The package, by step: `units` (scales, stages, units and costs), `plans` (a scale
read and checked), `state` (reproduce.json), `rates` (rates and projections) and
`runner` (each unit's job).
"""

from __future__ import annotations

from navtuner_cli.pipelines.study.plans import plan
from navtuner_cli.pipelines.study.rates import projection
from navtuner_cli.pipelines.study.runner import format_plan, run
from navtuner_cli.pipelines.study.state import check_resumable, read_state, select
from navtuner_cli.pipelines.study.units import SCALES, STAGES, STATE_FILE, Study, Unit

__all__ = [
    "SCALES", "STAGES", "STATE_FILE", "Study", "Unit", "check_resumable", "format_plan",
    "plan", "projection", "read_state", "run", "select",
]  # fmt: skip
