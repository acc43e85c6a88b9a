"""Grid expansion: a composed sweep config -> one `Cell` per axis combination and seed.

`sweep.axes` maps either a config group (`world`, `tuner`, ...: a folder of
conf/) to option names, or a dotted config key (`obstacles.fraction`,
`tuner.params.max_depth`) to values. Each combination becomes Hydra overrides
(`world=campus`, `obstacles.fraction=0.5`) appended to the sweep's own
overrides and composed once, so a group axis swaps the whole option just as on
the command line; the seeds of `sweep.seeds` then vary only `EpisodeSpec.seed`.
"""

from __future__ import annotations

import dataclasses
import itertools
import math
import re
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

from navtuner_cli.config import compose, episode_spec
from navtuner_cli.errors import NavTunerError
from navtuner_cli.paths import conf_dir
from navtuner_cli.spec import EpisodeSpec

_OPTION = re.compile(r"^[A-Za-z0-9_][A-Za-z0-9_./-]*$")
_PLAIN_STR = re.compile(r"^[A-Za-z_][A-Za-z0-9_]*$")
_HYDRA_WORDS = {"true", "false", "null", "nan", "inf", "none"}


@dataclass(frozen=True)
class Cell:
    """One episode of a sweep: its axis values (with `seed`), overrides and spec."""

    axes: dict
    overrides: tuple[str, ...]
    spec: EpisodeSpec

    @property
    def key(self) -> str:
        return self.spec.key()


def seeds_of(sweep) -> list[int]:
    """`sweep.seeds` as a list: a count n gives seed_start .. seed_start + n - 1."""
    seeds = sweep.seeds
    start = sweep.seed_start
    if _is_int(seeds):
        if seeds < 0:
            raise NavTunerError(f"sweep.seeds must be a count >= 0 or a list, got {seeds}")
        if not _is_int(start):
            raise NavTunerError(f"sweep.seed_start must be an integer, got {start!r}")
        return list(range(int(start), int(start) + int(seeds)))
    if isinstance(seeds, Sequence) and not isinstance(seeds, str):
        out = list(seeds)
        bad = [s for s in out if not _is_int(s)]
        if bad:
            raise NavTunerError(f"sweep.seeds must hold integers, got {bad[0]!r}")
        out = [int(s) for s in out]
        if len(set(out)) != len(out):
            raise NavTunerError("sweep.seeds lists a seed twice")
        return out
    raise NavTunerError(f"sweep.seeds must be a count or a list of integers, got {seeds!r}")


def axes_of(cfg) -> dict[str, list]:
    """`sweep.axes` as a plain {axis: [values]} dict, checked."""
    from omegaconf import OmegaConf

    raw = cfg.sweep.axes
    if raw is None:
        return {}
    axes = OmegaConf.to_container(raw, resolve=True) if OmegaConf.is_config(raw) else raw
    if not isinstance(axes, dict):
        raise NavTunerError(f"sweep.axes must map keys to value lists, got {axes!r}")
    out = {}
    for name, values in _flatten(axes).items():
        if name in ("seed", "sweep") or name.startswith("sweep.") or name.startswith("hydra"):
            raise NavTunerError(f"sweep.axes: {name!r} cannot be an axis (seeds go in sweep.seeds)")
        if not isinstance(values, list):
            raise NavTunerError(f"sweep.axes.{name} must be a list of values, got {values!r}")
        out[str(name)] = values
    return out


def _flatten(axes: dict, prefix: str = "") -> dict:
    """Nested axes ({obstacles: {rho: [...]}}, as `sweep.axes.obstacles.rho=[...]` gives)
    as dotted keys."""
    out = {}
    for name, values in axes.items():
        key = f"{prefix}{name}"
        if isinstance(values, dict):
            out.update(_flatten(values, key + "."))
        else:
            out[key] = values
    return out


def group_names() -> set[str]:
    """Config groups (folders of conf/ holding options), e.g. world, tuner."""
    root = conf_dir()
    return {p.name for p in root.iterdir() if p.is_dir() and p.name != "hydra"}


@dataclass(frozen=True)
class _Axis:
    name: str
    values: list
    overrides: list[str]  # the Hydra override of each value
    group: bool
    force_add: bool = False  # a new key of a free-form dict (tuner.params)


def _axes(cfg, axes: dict[str, list]) -> list[_Axis]:
    from omegaconf import DictConfig, OmegaConf

    groups = group_names()
    out = []
    for name, values in axes.items():
        if "." not in name:
            if name not in groups:
                raise NavTunerError(
                    f"sweep.axes: unknown axis {name!r}; use a config group "
                    f"({', '.join(sorted(groups))}) or a dotted key such as obstacles.fraction"
                )
            for v in values:
                if not isinstance(v, str) or not _OPTION.match(v):
                    raise NavTunerError(f"sweep.axes.{name}: {v!r} is not a {name} option name")
            out.append(_Axis(name, values, [f"{name}={v}" for v in values], group=True))
            continue
        parent_key, _, leaf = name.rpartition(".")
        parent = OmegaConf.select(cfg, parent_key, default=None)
        # A free-form dict such as tuner.params takes new keys; a typed section must
        # already have the key, so a typo is refused with the key named.
        add = (
            isinstance(parent, DictConfig)
            and OmegaConf.get_type(parent) is dict
            and leaf not in parent
        )
        ovs = [f"{'+' if add else ''}{name}={format_value(v)}" for v in values]
        out.append(_Axis(name, values, ovs, group=False, force_add=add))
    return out


def expand(cfg, base_overrides: Sequence[str] = ()) -> list[Cell]:
    """Every (axis combination x seed) of the sweep, each composed and validated.

    `base_overrides` are the overrides `cfg` was composed from. Hydra composes
    each combination of the group axes once (base overrides + group overrides);
    key axes are then set on a copy of that composition, as Hydra would apply
    them, before interpolations are resolved. Raises NavTunerError on an empty grid.
    """
    axes = axes_of(cfg)
    seeds = seeds_of(cfg.sweep)
    for name, values in axes.items():
        if not values:
            raise NavTunerError(f"empty grid: sweep.axes.{name} has no values")
    if not seeds:
        raise NavTunerError("empty grid: sweep.seeds gives no seeds")
    spec_axes = _axes(cfg, axes)
    base = list(base_overrides)
    group_cfgs: dict[tuple[str, ...], object] = {}
    cells: list[Cell] = []
    seen: dict[str, dict] = {}
    for combo in itertools.product(*(range(len(a.values)) for a in spec_axes)):
        chosen = [(a, j) for a, j in zip(spec_axes, combo, strict=True)]
        group_ovs = tuple(a.overrides[j] for a, j in chosen if a.group)
        if group_ovs not in group_cfgs:
            group_cfgs[group_ovs] = compose(base + list(group_ovs), resolve=False)
        spec = _cell_spec(group_cfgs[group_ovs], [(a, a.values[j]) for a, j in chosen if not a.group])
        values = {a.name: a.values[j] for a, j in chosen}
        overrides = tuple(a.overrides[j] for a, j in chosen)
        for seed in seeds:
            cell = Cell(
                axes={**values, "seed": seed},
                overrides=(*overrides, f"seed={seed}"),
                spec=dataclasses.replace(spec, seed=seed),
            )
            if cell.key in seen:
                raise NavTunerError(
                    f"sweep.axes gives the same episode twice: {seen[cell.key]} and {cell.axes}"
                )
            seen[cell.key] = cell.axes
            cells.append(cell)
    return cells


def _cell_spec(group_cfg, key_values: list[tuple[_Axis, Any]]) -> EpisodeSpec:
    import copy

    from omegaconf import OmegaConf

    from navtuner_cli.config import error_line

    cfg = copy.deepcopy(group_cfg)
    for axis, value in key_values:
        try:
            OmegaConf.update(cfg, axis.name, value, merge=True, force_add=axis.force_add)
        except Exception as exc:
            raise NavTunerError(f"sweep.axes.{axis.name}={value!r}: {error_line(exc)}") from None
    try:
        OmegaConf.resolve(cfg)
    except Exception as exc:
        raise NavTunerError(error_line(exc)) from None
    return episode_spec(cfg)


def format_value(value: Any) -> str:
    """A Python value as Hydra override grammar that parses back to the same value."""
    if value is None:
        return "null"
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, int):
        return str(value)
    if isinstance(value, float):
        if math.isnan(value):
            return "nan"
        if math.isinf(value):
            return "inf" if value > 0 else "-inf"
        return repr(value)
    if isinstance(value, str):
        if _PLAIN_STR.match(value) and value.lower() not in _HYDRA_WORDS:
            return value
        return "'" + value.replace("\\", "\\\\").replace("'", "\\'") + "'"
    if isinstance(value, list | tuple):
        return "[" + ",".join(format_value(v) for v in value) + "]"
    if isinstance(value, dict):
        return "{" + ",".join(f"{k}:{format_value(v)}" for k, v in value.items()) + "}"
    raise NavTunerError(f"cannot express {value!r} as a config value")


def _is_int(value) -> bool:
    return isinstance(value, int) and not isinstance(value, bool)
