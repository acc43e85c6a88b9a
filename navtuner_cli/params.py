"""The tunable parameter space of the local/global planners (REFERENCE section 2).

`Params` is a plain frozen value holding the 7 parameters; `SPACE_2D` and
`SPACE_7D` list which parameters a tuner controls. Bin indices encode/decode
to values; out-of-range values are refused with a clear error.
"""

from __future__ import annotations

import dataclasses
import numbers
from dataclasses import dataclass

import numpy as np

from navtuner_cli.errors import NavTunerError


@dataclass(frozen=True)
class Params:
    max_depth: float = 3.0  # d_LA, egocircle radius / look-ahead [m]
    planner_frequency: float = 1.0  # f_GP, global replanning rate [Hz]
    selection_cost_hysteresis: float = 0.7  # cost factor of the followed candidate [-]
    switching_blocking_period: float = 0.0  # min time between candidate switches [s]
    selection_prefer_initial_plan: float = 0.95  # cost factor of the global-plan class [-]
    inflation_dist: float = 0.2  # optimiser obstacle penalty range [m]
    feasibility_check_no_poses: int = 5  # poses collision-checked [-]

    def replace(self, **changes) -> Params:
        return dataclasses.replace(self, **changes)

    def as_dict(self) -> dict:
        return dataclasses.asdict(self)


NAMES: tuple[str, ...] = tuple(f.name for f in dataclasses.fields(Params))

# Short names used in the paper and in figures.
SYMBOLS = {
    "max_depth": "d_LA",
    "planner_frequency": "f_GP",
    "selection_cost_hysteresis": "hysteresis",
    "switching_blocking_period": "blocking period",
    "selection_prefer_initial_plan": "prefer initial",
    "inflation_dist": "inflation dist",
    "feasibility_check_no_poses": "feasibility poses",
}

UNITS = {
    "max_depth": "m",
    "planner_frequency": "Hz",
    "selection_cost_hysteresis": "",
    "switching_blocking_period": "s",
    "selection_prefer_initial_plan": "",
    "inflation_dist": "m",
    "feasibility_check_no_poses": "",
}

BINS: dict[str, tuple[float, ...]] = {
    "max_depth": tuple(1.0 + 0.5 * i for i in range(10)),
    "planner_frequency": (1 / 16, 1 / 8, 1 / 4, 1 / 2, 1.0),
    "selection_cost_hysteresis": (0.175, 0.35, 0.7, 1.4, 2.0),
    "switching_blocking_period": (0.0, 1.0, 2.0, 4.0, 8.0),
    "selection_prefer_initial_plan": (0.0, 0.25, 0.5, 0.75, 0.95),
    "inflation_dist": (0.1, 0.2, 0.4, 0.8, 1.6),
    "feasibility_check_no_poses": (1, 2, 5, 10, 20),
}

DEFAULTS = Params()

SPACE_2D: tuple[str, ...] = ("max_depth", "planner_frequency")
SPACE_7D: tuple[str, ...] = NAMES
SPACES = {"2d": SPACE_2D, "7d": SPACE_7D}


def space(name: str) -> tuple[str, ...]:
    try:
        return SPACES[name]
    except KeyError:
        raise NavTunerError(f"unknown parameter space {name!r}; choose one of {sorted(SPACES)}") from None


def bin_index(name: str, value: float) -> int:
    """Index of `value` among the bins of parameter `name` (exact match within 1e-9)."""
    bins = np.asarray(BINS[_check_name(name)], dtype=float)
    hits = np.flatnonzero(np.abs(bins - float(value)) <= 1e-9 * max(1.0, abs(float(value))))
    if hits.size == 0:
        raise NavTunerError(f"{name}={value} is not one of its bins {list(BINS[name])}")
    return int(hits[0])


def nearest_bin(name: str, value: float) -> int:
    """Index of the bin nearest to `value` (used to snap regressor outputs)."""
    bins = np.asarray(BINS[_check_name(name)], dtype=float)
    return int(np.argmin(np.abs(bins - float(value))))


def bin_value(name: str, index: int):
    bins = BINS[_check_name(name)]
    if not 0 <= int(index) < len(bins):
        raise NavTunerError(f"bin index {index} out of range for {name} ({len(bins)} bins)")
    value = bins[int(index)]
    return int(value) if name == "feasibility_check_no_poses" else float(value)


def encode(params: Params, names: tuple[str, ...] = NAMES) -> np.ndarray:
    """Bin indices of `params` for the parameters `names` (values must lie on bins)."""
    return np.array([bin_index(n, getattr(params, n)) for n in names], dtype=np.int64)


def decode(indices, names: tuple[str, ...] = NAMES, base: Params = DEFAULTS) -> Params:
    """`base` with the parameters `names` set to the bins `indices`."""
    indices = list(np.asarray(indices).reshape(-1))
    if len(indices) != len(names):
        raise NavTunerError(f"expected {len(names)} bin indices, got {len(indices)}")
    return base.replace(**{n: bin_value(n, i) for n, i in zip(names, indices, strict=True)})


def validate(params: Params) -> Params:
    """Refuse values outside the span of a parameter's bins."""
    for n in NAMES:
        v = getattr(params, n)
        lo, hi = min(BINS[n]), max(BINS[n])
        if not (lo - 1e-9 <= float(v) <= hi + 1e-9):
            raise NavTunerError(f"{n}={v} is outside its range [{lo}, {hi}]")
    if int(params.feasibility_check_no_poses) != params.feasibility_check_no_poses:
        raise NavTunerError("feasibility_check_no_poses must be an integer")
    return params


def from_mapping(values: dict, base: Params = DEFAULTS) -> Params:
    unknown = sorted(set(values) - set(NAMES))
    if unknown:
        raise NavTunerError(f"unknown parameter {unknown[0]!r}; known: {', '.join(NAMES)}")
    changes = dict(values)
    for name, value in changes.items():
        if isinstance(value, bool) or not isinstance(value, numbers.Real):
            raise NavTunerError(f"{name} must be a number, got {value!r}")
    if "feasibility_check_no_poses" in changes:
        poses = changes["feasibility_check_no_poses"]
        if int(poses) != poses:
            raise NavTunerError(f"feasibility_check_no_poses must be an integer, got {poses!r}")
        changes["feasibility_check_no_poses"] = int(poses)
    return validate(base.replace(**{k: v for k, v in changes.items()}))


def _check_name(name: str) -> str:
    if name not in BINS:
        raise NavTunerError(f"unknown parameter {name!r}; known: {', '.join(NAMES)}")
    return name


def planner_params(planner) -> Params:
    """The 7 tunable parameters configured in a planner spec (`spec.PlannerSpec`)."""
    return validate(Params(**{n: getattr(planner, n) for n in NAMES}))


def params_text(values: dict) -> str:
    """Parameter values as a reader sees them: "d_LA 4.5, f_GP 0.25, ..." (in order given)."""
    return ", ".join(f"{SYMBOLS[k]} {v:g}" for k, v in values.items())
