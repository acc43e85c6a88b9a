"""The best-value oracle tuner (BV, REFERENCE section 4).

It reads the true local obstacle spacing rho at the robot from the world
(`World.density_at`) and applies, for every parameter in the best-values file,
that parameter's best value at the table rho nearest to it. The curves come
from `navtuner collect` (`best_values.json`, read with `policy.bestvalues`);
none are written into code.

Where there is no density to read (NaN: no random obstacles there) or rho lies
outside the table's range [min rho, max rho], a parameter keeps the planner's
configured value: the curves say nothing about scenes they were not measured
in. Parameters absent from the file always keep the planner's values.
"""

from __future__ import annotations

import math

import numpy as np

from navtuner_cli import params as P
from navtuner_cli.params import Params, planner_params
from navtuner_cli.spec import TunerSpec
from navtuner_cli.tuners.base import Observation, TunerContext
from navtuner_cli.tuners.lookup import best_values_path

# A rho this close to a table end still counts as inside the table [m].
_RHO_TOL = 1e-6


def read_best_values(path) -> dict:
    """The validated best-values table (`policy.bestvalues`)."""
    from navtuner_cli.policy import bestvalues

    return bestvalues.read(path)


class BestValueCurves:
    """Best value per table rho for each parameter of a best-values table."""

    def __init__(self, table: dict):
        self.rhos = np.asarray(table["rhos"], dtype=float)
        self.best = {
            name: np.asarray(entry["best"], dtype=float)
            for name, entry in table["parameters"].items()
        }

    def values_at(self, rho: float) -> dict | None:
        """{parameter: best value} at the table rho nearest to `rho`; None when
        rho is NaN or outside the table's range."""
        if rho is None or not math.isfinite(rho):
            return None
        if rho < self.rhos[0] - _RHO_TOL or rho > self.rhos[-1] + _RHO_TOL:
            return None
        i = int(np.argmin(np.abs(self.rhos - rho)))
        out = {}
        for name, best in self.best.items():
            v = best[i]
            out[name] = int(round(v)) if name == "feasibility_check_no_poses" else float(v)
        return out


class OracleTuner:
    def __init__(self, spec: TunerSpec, runs_dir="runs"):
        self.name = spec.name
        self.path = best_values_path(spec, runs_dir)
        self.curves = BestValueCurves(read_best_values(self.path))
        self._world = None
        self._base: Params | None = None
        self.last_rho = math.nan  # density read at the latest call [m]

    def reset(self, context: TunerContext) -> Params:
        self._world = context.world
        self._base = planner_params(context.spec.planner)
        return self._base

    def act(self, observation: Observation) -> Params:
        if self._world is None or self._base is None:
            raise RuntimeError("OracleTuner.act called before reset")
        x, y = float(observation.pose[0]), float(observation.pose[1])
        self.last_rho = float(self._world.density_at(x, y))
        values = self.curves.values_at(self.last_rho)
        if values is None:
            return self._base
        return P.from_mapping(values, base=self._base)
