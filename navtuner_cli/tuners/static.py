"""The static tuner: the best fixed parameters a search found for the episode's scene.

It applies, for the whole episode, the entry of a static_best.json
(`navtuner tune-static`; `tuner.best_values=PATH`, or the newest under
paths.runs_dir) whose world and obstacle condition the episode meets
(`navtuner_cli.policy.static_best.select`). The searched parameters take the entry's
values; the others keep the planner's configured values.
"""

from __future__ import annotations

from navtuner_cli import params as P
from navtuner_cli.params import Params, planner_params
from navtuner_cli.policy import static_best
from navtuner_cli.spec import TunerSpec
from navtuner_cli.tuners.base import Observation, TunerContext
from navtuner_cli.tuners.lookup import static_best_path


class StaticTuner:
    def __init__(self, spec: TunerSpec, runs_dir="runs"):
        self.name = spec.name
        self.path = static_best_path(spec, runs_dir)
        self.table = static_best.read(self.path)
        self.entry: dict | None = None
        self._params: Params | None = None

    def reset(self, context: TunerContext) -> Params:
        self.entry = static_best.select(self.table, context.spec, str(self.path))
        base = planner_params(context.spec.planner)
        self._params = P.from_mapping(self.entry["params"], base=base)
        return self._params

    def act(self, observation: Observation) -> Params:
        if self._params is None:
            raise RuntimeError("StaticTuner.act called before reset")
        return self._params
