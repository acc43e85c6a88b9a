"""The fixed tuner: DV, or any fixed parameters from config, for the whole episode."""

from __future__ import annotations

from navtuner_cli import params as P
from navtuner_cli.params import Params, planner_params
from navtuner_cli.spec import TunerSpec
from navtuner_cli.tuners.base import Observation, TunerContext


class FixedTuner:
    def __init__(self, spec: TunerSpec):
        self.name = spec.name
        self._overrides = dict(spec.params)
        P.from_mapping(self._overrides)  # refuse unknown names and out-of-range values early
        self._params: Params | None = None

    def reset(self, context: TunerContext) -> Params:
        base = planner_params(context.spec.planner)
        self._params = P.from_mapping(self._overrides, base=base)
        return self._params

    def act(self, observation: Observation) -> Params:
        return self._params if self._params is not None else observation.params
