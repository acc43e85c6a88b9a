"""Config composition: Hydra overrides in, validated typed specs out.

The schema is the dataclasses of `navtuner_cli.spec` plus the orchestration
sections (executor, sweep, paths), registered in Hydra's ConfigStore so an
unknown key or a wrong type fails with a one-line `NavTunerError` naming it.

Every value's type and range is then checked against one table, `RULES` (one
entry per schema field; a test keeps the two in step), whenever a config is
composed and whenever an episode spec is made from one: the same check for
every command and for every cell of a sweep, before anything is written.
"""

from __future__ import annotations

import dataclasses
import math
import re
from collections.abc import Callable, Iterable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from navtuner_cli.errors import NavTunerError
from navtuner_cli.paths import conf_dir, runs_dir  # noqa: F401 - part of the config API
from navtuner_cli.spec import (
    EpisodeSpec,
)


@dataclass
class ExecutorSpec:
    kind: str = "local"  # local | dask
    n_jobs: int = 0  # local: worker processes; 0 = all cores
    backend: str = "loky"  # joblib backend for local execution
    address: str = ""  # dask: scheduler address, tcp://HOST:PORT
    connect_timeout: float = 10.0  # dask: seconds to wait for the scheduler [s]


@dataclass
class SweepSpec:
    name: str = "default"
    axes: dict[str, Any] = field(default_factory=dict)
    seeds: Any = 1  # a count (starting at seed_start) or a list of seeds
    seed_start: int = 0
    episode_fn: str = "navtuner_cli.experiment.episode:run_episode"  # module:function


@dataclass
class CollectSpec:
    """Batch data for the best values and the supervised tuners (`navtuner collect`)."""

    name: str = "collect"  # run folder runs/<name>/
    parameters: list[str] = field(default_factory=lambda: ["max_depth", "planner_frequency"])
    rhos: list[float] = field(default_factory=lambda: [0.75, 1.0, 1.25, 1.5])  # [m]
    runs: int = 10  # episodes (seeds) per (parameter, rho, bin) cell
    seed_start: int = 0
    obstacles: int = 200  # obstacle count per episode (the maze maximum)
    timeout: float | None = None  # episode time limit [s]; null: episode.timeout
    bins: dict[str, Any] = field(default_factory=dict)  # per parameter: subset of its bins
    episode_fn: str = "navtuner_cli.learn.dataset:collect_episode"  # module:function


@dataclass
class StaticSpec:
    """The search for the best fixed parameters (`navtuner tune-static`)."""

    name: str = "static"  # run folder runs/<name>/
    space: str = "2d"  # 2d | 7d: the parameters searched, on their bins
    trials: int = 30  # trials per study (a rerun with more continues the study)
    batch: int = 4  # trials evaluated together on the executor
    seeds: Any = 40  # training seeds of every trial: a count (from seed_start) or a list
    seed_start: int = 20000
    per: str = "level"  # level: one study per (world, level); world: one per world
    worlds: list[str] = field(default_factory=lambda: ["maze"])
    levels: list[float] = field(default_factory=lambda: [1.0])  # obstacle fractions
    sampler_seed: int = 0  # TPE sampler seed
    startup: int | None = None  # random trials before TPE models; null: min(10, trials // 3)
    timeout: float | None = None  # episode time limit [s]; null: episode.timeout
    episode_fn: str = "navtuner_cli.experiment.episode:run_episode"  # module:function


@dataclass
class PathsSpec:
    runs_dir: str = "runs"
    # a tuner finding no file of its own (config, runs folder) uses the one shipped
    # with the package (navtuner_cli/shipped/); `navtuner reproduce` turns this off
    shipped: bool = True
    # the id of the study this config runs in (set by `navtuner reproduce`, recorded in
    # the models it trains): its tuners refuse a model trained elsewhere; "" = none
    study: str = ""


@dataclass
class NavTunerConfig(EpisodeSpec):
    """The whole config: the episode sections plus orchestration."""

    executor: ExecutorSpec = field(default_factory=ExecutorSpec)
    sweep: SweepSpec = field(default_factory=SweepSpec)
    paths: PathsSpec = field(default_factory=PathsSpec)
    collect: CollectSpec = field(default_factory=CollectSpec)
    static: StaticSpec = field(default_factory=StaticSpec)


_registered = False


def register_schema() -> None:
    global _registered
    if _registered:
        return
    from hydra.core.config_store import ConfigStore

    ConfigStore.instance().store(name="navtuner_schema", node=NavTunerConfig)
    _registered = True


def compose(
    overrides: list[str] | tuple[str, ...] = (), config_name: str = "config", resolve: bool = True
):
    """Compose the config with Hydra overrides; return a validated DictConfig.

    `resolve=False` keeps interpolations, for callers that change values first.
    """
    from hydra import compose as hydra_compose
    from hydra import initialize_config_dir
    from hydra.core.global_hydra import GlobalHydra
    from omegaconf import OmegaConf

    register_schema()
    GlobalHydra.instance().clear()
    try:
        with initialize_config_dir(config_dir=str(conf_dir()), version_base="1.3"):
            cfg = hydra_compose(config_name=config_name, overrides=normalize_overrides(overrides))
        if resolve:
            OmegaConf.resolve(cfg)
            check_values(OmegaConf.to_container(cfg, resolve=True))
    except NavTunerError:
        raise
    except Exception as exc:  # Hydra / OmegaConf errors: one line for the user
        raise NavTunerError(error_line(exc)) from None
    finally:
        GlobalHydra.instance().clear()
    return cfg


def normalize_overrides(overrides: list[str] | tuple[str, ...]) -> list[str]:
    """Let `sweep.axes={...}` and `sweep.axes.KEY=[...]` add axes, and
    `tuner.params.NAME=VALUE` set a fixed tuner's parameter.

    Hydra merges a dict override into the existing (struct) dict, so a plain
    override could not introduce a new axis; the force-add form merges the given
    axes into those of the config (a preset's axes stay unless replaced; remove
    one with `~sweep.axes.KEY`).
    """
    out = []
    for ov in overrides:
        if ov.startswith("sweep.axes=") or ov.startswith("sweep.axes."):
            ov = "++" + ov
        elif ov.startswith("tuner.params."):
            # The fixed tuner's overrides live in a free dict: add or replace a key.
            ov = "++" + ov
        out.append(ov)
    return out


def owned_override(overrides, prefixes, keys) -> str | None:
    """The key of the first override a command sets itself: one under a section of
    `prefixes` (tuner, sweep, ...) or one of `keys` (obstacles.fraction); None if none."""
    for ov in overrides:
        key = ov.split("=", 1)[0].lstrip("+~")
        head = key.split(".", 1)[0].split("@", 1)[0]
        if head in prefixes or key in keys:
            return key
    return None


def refuse_owned(overrides, prefixes, keys, message: str) -> None:
    """Refuse (NavTunerError) an override a command sets itself (`owned_override`);
    `message` says why, with `{key}` standing for the key of the override."""
    key = owned_override(overrides, prefixes, keys)
    if key is not None:
        raise NavTunerError(message.format(key=key))


def to_object(cfg) -> NavTunerConfig:
    from omegaconf import OmegaConf

    try:
        obj = OmegaConf.to_object(cfg)
    except Exception as exc:
        raise NavTunerError(error_line(exc)) from None
    return obj


def episode_spec(cfg) -> EpisodeSpec:
    """The episode part of a composed config as a plain `EpisodeSpec`."""
    obj = cfg if isinstance(cfg, NavTunerConfig) else to_object(cfg)
    parts = {f.name: getattr(obj, f.name) for f in dataclasses.fields(EpisodeSpec)}
    spec = EpisodeSpec(**parts)
    check_values(spec.to_dict(), EPISODE_SECTIONS)
    return spec


def load_spec(overrides: list[str] | tuple[str, ...] = ()) -> EpisodeSpec:
    return episode_spec(compose(overrides))


def load_runnable_spec(
    overrides: list[str] | tuple[str, ...] = (), note: Callable[[str], None] | None = None
) -> EpisodeSpec:
    """`load_spec` with the tuner's files resolved under the config's runs folder
    (`with_tuner_files`): the spec of an episode about to run here."""
    cfg = compose(overrides)
    return with_tuner_files(episode_spec(cfg), runs_dir(cfg), **tuner_file_options(cfg, note))


def tuner_file_options(cfg, note: Callable[[str], None] | None = None) -> dict:
    """The `with_tuner_files` options a composed config sets (paths.shipped, paths.study)."""
    return {"shipped": bool(cfg.paths.shipped), "study": str(cfg.paths.study), "note": note}


def with_tuner_files(
    spec: EpisodeSpec,
    runs: Path | str,
    *,
    shipped: bool = True,
    study: str = "",
    note: Callable[[str], None] | None = None,
) -> EpisodeSpec:
    """`spec` with the files its tuner reads (trained model, best values) as absolute
    paths, where the config leaves them empty the newest under `runs`, else (with
    `shipped`) the one shipped with the package: episodes then record which files
    they used, and workers elsewhere need no lookup. `note` gets the line naming the
    file and where it came from (`lookup.Found.line`). The tuner is built once here,
    so a missing, damaged or foreign file (a truncated model, a model of another
    space or another study, a best-values file that is not one) is a one-line error
    before anything runs, not an error in every episode."""
    from navtuner_cli.tuners.lookup import locate
    from navtuner_cli.tuners.registry import make_tuner

    tuner, found = locate(spec.tuner, runs, shipped=shipped, study=study)
    make_tuner(tuner, runs)
    if found is not None and note is not None:
        note(found.line(tuner.name))
    return spec if tuner == spec.tuner else dataclasses.replace(spec, tuner=tuner)


_SWEEP_NAME = re.compile(r"^[A-Za-z0-9_.-]+$")


def check_sweep_name(name: str) -> str:
    return check_name("sweep name", name)


def check_name(what: str, name) -> str:
    """A name that becomes a folder (a sweep, a collection, a tuner's models)."""
    if not isinstance(name, str) or not _SWEEP_NAME.match(name) or name in {".", ".."}:
        raise NavTunerError(f"bad {what} {name!r}: use only letters, digits, '_', '.', '-'")
    return name


def error_line(exc: BaseException) -> str:
    text = str(exc).strip() or type(exc).__name__
    lines = [ln.strip() for ln in text.splitlines() if ln.strip()]
    # OmegaConf appends "full_key: ..., object_type=..." lines; keep the message and the key.
    head = lines[0] if lines else type(exc).__name__
    key = next((ln for ln in lines[1:] if ln.startswith("full_key:")), "")
    if key and key.split(":", 1)[1].strip() and key.split(":", 1)[1].strip() not in head:
        head = f"{head} ({key})"
    # Hydra lists a group's options on the lines after "Available options in 'G':".
    for i, ln in enumerate(lines[1:], start=1):
        if ln.startswith("Available options"):
            options = []
            for opt in lines[i + 1 :]:
                if opt.startswith("Config search path"):
                    break
                options.append(opt)
            head = f"{head}; choose one of: {', '.join(options)}"
            break
    cause = exc.__cause__
    if cause is not None and str(cause).strip() and str(cause).strip() not in head:
        head = f"{head}: {str(cause).strip().splitlines()[0]}"
    return head


# --- value rules: the type and range of every config value, in one table ------------------


@dataclass(frozen=True)
class Rule:
    """What one config value may be: its type, a range or a set of choices, and
    whether null is allowed. `check` adds a semantic test the table cannot say
    (it raises NavTunerError); `items` is the rule of each element of a list."""

    kind: str  # int | float | bool | str | list | dict | any
    lo: float | None = None
    hi: float | None = None
    lo_open: bool = False
    hi_open: bool = False
    choices: tuple = ()
    also: tuple = ()  # accepted besides the range, e.g. -1 meaning "automatic"
    null: bool = False
    nonempty: bool = False
    items: Rule | None = None
    check: Callable[[str, Any], None] | None = None

    def describe(self) -> str:
        if self.choices:
            what = "one of " + ", ".join(str(c) for c in self.choices)
        elif self.lo is not None or self.hi is not None:
            noun = "an integer " if self.kind == "int" else ""
            if self.lo is not None and self.hi is not None:
                what = (
                    f"{noun}in {'(' if self.lo_open else '['}{_num(self.lo)}, "
                    f"{_num(self.hi)}{')' if self.hi_open else ']'}"
                )
            elif self.lo is not None:
                what = f"{noun}{'>' if self.lo_open else '>='} {_num(self.lo)}"
            else:
                what = f"{noun}{'<' if self.hi_open else '<='} {_num(self.hi)}"
        else:
            what = {
                "int": "an integer", "float": "a number", "bool": "true or false",
                "str": "a non-empty string" if self.nonempty else "a string",
                "list": "a non-empty list" if self.nonempty else "a list",
                "dict": "a mapping",
            }.get(self.kind, "a value")  # fmt: skip
        if self.also:
            what = " or ".join(_num(a) for a in self.also) + " or " + what
        return what + (" or null" if self.null else "")


def _num(x) -> str:
    return str(int(x)) if isinstance(x, float) and x.is_integer() else str(x)


def Int(lo=None, hi=None, **kw) -> Rule:  # noqa: N802 - rule constructors read as types
    return Rule("int", lo=lo, hi=hi, **kw)


def Real(lo=None, hi=None, *, gt=None, lt=None, **kw) -> Rule:  # noqa: N802
    """A finite number in [lo, hi]; `gt` / `lt` give open bounds instead."""
    return Rule(
        "float",
        lo=gt if gt is not None else lo,
        hi=lt if lt is not None else hi,
        lo_open=gt is not None,
        hi_open=lt is not None,
        **kw,
    )


def OneOf(*choices, kind: str = "str") -> Rule:  # noqa: N802
    return Rule(kind, choices=tuple(choices))


FLAG = Rule("bool")
TEXT = Rule("str")
NAME = Rule("str", check=check_name)  # becomes a folder name
POS = Real(gt=0.0)  # > 0
NONNEG = Real(0.0)  # >= 0
FRACTION = Real(0.0, 1.0)
COUNT = Int(1)  # an integer >= 1


def _fixed_params(key: str, value) -> None:
    from navtuner_cli.params import from_mapping

    try:
        from_mapping(dict(value))
    except NavTunerError as exc:
        raise NavTunerError(f"{key}: {exc}") from None


def _is_count(x) -> bool:
    return isinstance(x, int) and not isinstance(x, bool)


def _once_each(key: str, value, what: str) -> None:
    if len(set(value)) != len(value):
        raise NavTunerError(f"{key} lists a {what} twice")


def _seed_count_or_list(key: str, value) -> None:
    """A count >= 1 (from the section's seed_start) or a non-empty list of seeds >= 0."""
    if _is_count(value):
        if value < 1:
            raise NavTunerError(f"{key} must be a count >= 1 or a list, got {value}")
    elif isinstance(value, list | tuple) and value:
        if not all(_is_count(s) and s >= 0 for s in value):
            raise NavTunerError(f"{key} must hold integers >= 0")
        _once_each(key, value, "seed")
    else:
        raise NavTunerError(f"{key} must be a count >= 1 or a list of seeds, got {value!r}")


def world_names() -> list[str]:
    """The world presets of conf/world/."""
    return sorted(p.stem for p in (conf_dir() / "world").glob("*.yaml"))


def _known_worlds(key: str, value) -> None:
    known = world_names()
    for w in value:
        if w not in known:
            raise NavTunerError(f"{key}: unknown world {w!r}; choose from {known}")
    _once_each(key, value, "world")


def _fractions(key: str, value) -> None:
    if not all(isinstance(f, int | float) and not isinstance(f, bool) and math.isfinite(f)
               and 0.0 <= f <= 1.0 for f in value):  # fmt: skip
        raise NavTunerError(
            f"{key} must be a non-empty list of obstacle fractions in [0, 1], got {list(value)}"
        )
    _once_each(key, value, "level")


def _tunable_rules() -> dict[str, Rule]:
    """The planner's 7 tunable parameters: within the span of their bins, as every
    tuner's values are (`params.validate`)."""
    from navtuner_cli import params as P

    return {
        f"planner.{n}": (Int if n == "feasibility_check_no_poses" else Real)(
            min(P.BINS[n]), max(P.BINS[n])
        )
        for n in P.NAMES
    }


def _world_rules() -> dict[str, Rule]:
    """Rules of the world, its obstacles and the episode seed."""
    from navtuner_cli.worlds.base import OBSTACLE_TYPES, RHO_VALUES

    rho = OneOf(*RHO_VALUES, kind="float")
    return {
        "seed": Int(0),
        "world.name": Rule("str", nonempty=True),
        "world.layout": Int(0),
        "world.size": POS,
        "world.block": POS,
        "world.maze_cells": COUNT,
        "world.holes": Real(0.0, 1.0, null=True),
        "world.max_obstacles": Int(0),
        "world.data": TEXT,
        "world.resolution": Real(gt=0.0, hi=1.0),
        "world.index": Int(0),  # its upper end is the data's: worlds.barn.load_world
        "world.start_jitter": NONNEG,
        "world.yaw_jitter": Real(0.0, 180.0),
        "obstacles.count": Int(0, null=True),
        "obstacles.fraction": FRACTION,
        "obstacles.rho": rho,
        "obstacles.placement": OneOf("uniform", "nonuniform"),
        "obstacles.regions": COUNT,
        "obstacles.types": Rule("list", nonempty=True, items=OneOf(*OBSTACLE_TYPES)),
        "obstacles.strict": FLAG,
        "obstacles.max_tries": COUNT,
        "obstacles.clearance": NONNEG,
    }


def _robot_rules() -> dict[str, Rule]:
    """Rules of the robot and its depth sensor."""
    return {
        "robot.mode": OneOf("kinematic", "dynamic"),
        "robot.radius": POS,
        "robot.height": POS,
        "robot.max_v": POS,
        "robot.min_v": Real(hi=0.0),
        "robot.max_w": POS,
        "robot.acc_v": POS,
        "robot.acc_w": POS,
        "robot.dt": Real(gt=0.0, hi=0.2),  # at most one local planning period
        "robot.sensor_height": POS,
        "robot.wheel_radius": POS,
        "robot.wheel_separation": POS,
        "robot.mass": POS,
        "sensor.fov_deg": Real(gt=0.0, hi=360.0),
        "sensor.rays": COUNT,
        "sensor.range_min": NONNEG,
        "sensor.range_max": POS,
        "sensor.clip": POS,
        "sensor.raycast": OneOf("compiled", "pybullet"),
    }


def _planner_rules() -> dict[str, Rule]:
    """Rules of the navigation stack."""
    return {
        **_tunable_rules(),
        "planner.min_obstacle_dist": NONNEG,
        "planner.local_rate": POS,
        "planner.egocircle_bins": Int(8),
        "planner.goal_tolerance": POS,
        "planner.egocircle_points_per_bin": COUNT,
        "planner.gap_max_width": Real(gt=0.0, hi=2 * math.pi),
        "planner.band_spacing": POS,
        "planner.max_band_poses": Int(2),
        "planner.optimisation_iterations": Int(0),
        "planner.max_step": POS,
        "planner.weight_time": NONNEG,
        "planner.weight_obstacle": NONNEG,
        "planner.weight_inflation": NONNEG,
        "planner.weight_kinematics_nh": NONNEG,
        "planner.selection_obst_cost_scale": NONNEG,
        "planner.class_match_margin": Int(0),
        "planner.hash_cell": POS,
        "planner.costmap_inflation_radius": NONNEG,
        "planner.costmap_cost_scaling": NONNEG,
        "planner.unreachable_end_penalty": NONNEG,
        "planner.static_in_egocircle": FLAG,
        "planner.turn_lookahead": POS,
        "planner.turn_speed_floor": FRACTION,
        "planner.footprint_padding": NONNEG,
        "planner.footprint_model": OneOf("point", "circular"),
        "planner.blocked_replan_range": Real(0.0, also=(-1.0,)),
        "planner.recovery_after": NONNEG,
        "planner.recovery_turn_rate": NONNEG,
        "planner.recovery_speed": NONNEG,
    }


def _tuner_rules() -> dict[str, Rule]:
    """Rules of the tuner, its supervised fitting and its DQN training."""
    from navtuner_cli import params as P
    from navtuner_cli.vocab import ARCHS, INITS, OBSERVATIONS, TUNER_KINDS

    return {
        "tuner.name": NAME,
        "tuner.kind": OneOf(*TUNER_KINDS),
        "tuner.arch": OneOf(*ARCHS),
        "tuner.space": OneOf(*P.SPACES),
        "tuner.init": OneOf(*INITS),
        "tuner.model": TEXT,
        "tuner.best_values": TEXT,
        "tuner.observation": OneOf(*OBSERVATIONS),
        "tuner.params": Rule("dict", check=_fixed_params),
        "tuner.hidden": Rule("list", items=COUNT),
        "tuner.supervised.epochs": COUNT,
        "tuner.supervised.lr": POS,
        "tuner.supervised.optimizer": OneOf("adam", "sgd"),
        "tuner.supervised.momentum": Real(0.0, lt=1.0),
        "tuner.supervised.weight_decay": NONNEG,
        "tuner.supervised.batch_size": COUNT,
        "tuner.supervised.val_fraction": Real(0.0, lt=1.0),
        "tuner.supervised.patience": Int(1, null=True),  # null: no early stopping
        "tuner.supervised.min_delta": NONNEG,
        "tuner.dqn.lr": POS,
        "tuner.dqn.gamma": FRACTION,
        "tuner.dqn.buffer_size": COUNT,
        "tuner.dqn.batch_size": COUNT,
        "tuner.dqn.target_sync": COUNT,
        "tuner.dqn.learning_starts": Int(0),
        "tuner.dqn.train_every": COUNT,
        "tuner.dqn.grad_clip": POS,
        "tuner.dqn.huber_delta": POS,
        "tuner.dqn.reward_scale": POS,
        "tuner.dqn.eps_start": FRACTION,
        "tuner.dqn.eps_end": FRACTION,
        "tuner.dqn.n_step": COUNT,
        "tuner.dqn.eps_fraction": FRACTION,
        "tuner.dqn.eps_schedule": OneOf("linear", "exponential"),
        "tuner.dqn.rollouts": COUNT,
        "tuner.dqn.warm_rollouts": Int(0),
        "tuner.dqn.checkpoint_every": COUNT,
        "tuner.dqn.actors": COUNT,
        "tuner.dqn.episode_timeout": POS,
        "tuner.dqn.no_progress_timeout": NONNEG,
        "tuner.dqn.eval_every": Int(0),
        "tuner.dqn.eval_episodes": COUNT,
        "tuner.dqn.eval_seed_start": Int(0, 2**30 - 1),
        "tuner.dqn.train_seed": Int(0, 2**30 - 1, null=True),
    }


def _orchestration_rules() -> dict[str, Rule]:
    """Rules of the episode limits and the jobs around episodes: executor, sweep,
    paths, collection, static search."""
    from navtuner_cli.worlds.base import RHO_VALUES

    rho = OneOf(*RHO_VALUES, kind="float")
    return {
        "episode.timeout": POS,
        "episode.tuner_period": POS,
        "episode.no_progress_timeout": NONNEG,
        "episode.record_trace": FLAG,
        "episode.clock_start_distance": NONNEG,
        "executor.kind": OneOf("local", "dask"),
        "executor.n_jobs": Int(0),
        "executor.backend": OneOf("loky", "multiprocessing"),
        "executor.address": TEXT,
        "executor.connect_timeout": POS,
        "sweep.name": NAME,
        "sweep.axes": Rule("dict"),  # keys and values: grid.axes_of / grid.expand
        "sweep.seeds": Rule("any"),  # a count or a list: grid.seeds_of
        "sweep.seed_start": Int(0),
        "sweep.episode_fn": Rule("str", nonempty=True),  # importable: executors.resolve_fn
        "paths.runs_dir": Rule("str", nonempty=True),
        "paths.shipped": FLAG,
        "paths.study": TEXT,
        "collect.name": NAME,
        "collect.parameters": Rule("list", nonempty=True),  # names: collect.collect_settings
        "collect.rhos": Rule("list", nonempty=True, items=rho),
        "collect.runs": COUNT,
        "collect.seed_start": Int(0),
        "collect.obstacles": COUNT,
        "collect.timeout": Real(gt=0.0, null=True),
        "collect.bins": Rule("dict"),  # per parameter a subset of its bins: collect_settings
        "collect.episode_fn": Rule("str", nonempty=True),
        "static.name": NAME,
        "static.space": OneOf("2d", "7d"),
        "static.trials": COUNT,
        "static.batch": COUNT,
        "static.seeds": Rule("any", check=_seed_count_or_list),
        "static.seed_start": Int(0),
        "static.per": OneOf("level", "world"),
        "static.worlds": Rule("list", nonempty=True, check=_known_worlds),
        "static.levels": Rule("list", nonempty=True, check=_fractions),
        "static.sampler_seed": Int(),
        "static.startup": Int(1, null=True),
        "static.timeout": Real(gt=0.0, null=True),
        "static.episode_fn": Rule("str", nonempty=True),
    }


def _rules() -> dict[str, Rule]:
    sections = (_world_rules, _robot_rules, _planner_rules, _tuner_rules, _orchestration_rules)
    return {key: rule for section in sections for key, rule in section().items()}


# Values that must agree with each other: (smaller key, "<" or "<=", larger key).
RELATIONS: tuple[tuple[str, str, str], ...] = (
    ("sensor.range_min", "<", "sensor.range_max"),
    ("robot.sensor_height", "<=", "robot.height"),
)

EPISODE_SECTIONS = tuple(f.name for f in dataclasses.fields(EpisodeSpec))
_RULES: dict[str, Rule] | None = None


def rules() -> dict[str, Rule]:
    """The rule of every config value, by dotted key (built once: it imports the
    registries that list the choices)."""
    global _RULES
    if _RULES is None:
        _RULES = _rules()
    return _RULES


def check_values(data: dict, sections: Iterable[str] | None = None) -> None:
    """Check every value of a plain config dict (`to_container` / `asdict` output)
    against `rules()`; `sections` limits the check to those top-level keys.
    Raises NavTunerError naming the key, the rule and the value."""
    wanted = None if sections is None else set(sections)
    for key, rule in rules().items():
        head = key.split(".", 1)[0]
        if wanted is not None and head not in wanted:
            continue
        node = data
        for part in key.split("."):
            if not isinstance(node, dict) or part not in node:
                break
            node = node[part]
        else:
            check_value(key, node, rule)
    for small, op, large in RELATIONS:
        head = small.split(".", 1)[0]
        if (wanted is not None and head not in wanted) or head not in data:
            continue
        a, b = (_lookup(data, k) for k in (small, large))
        if not (a < b if op == "<" else a <= b):
            raise NavTunerError(f"{small} must be {op} {large}, got {a!r} and {b!r}")


def _below(value, bound, strict: bool) -> bool:
    """`value` violates the lower bound `bound` (None: no bound; strict: `>` required)."""
    return bound is not None and (value <= bound if strict else value < bound)


def _neg(x):
    return None if x is None else -x


def _lookup(data: dict, key: str):
    for part in key.split("."):
        data = data[part]
    return data


def check_value(key: str, value, rule: Rule) -> None:
    def bad() -> NavTunerError:
        return NavTunerError(f"{key} must be {rule.describe()}, got {value!r}")

    if value is None:
        if rule.null or rule.kind == "any":
            return
        raise bad()
    if rule.kind in ("int", "float"):
        is_int = isinstance(value, int) and not isinstance(value, bool)
        if rule.kind == "int" and not is_int:
            raise bad()
        if not (is_int or isinstance(value, float)) or not math.isfinite(value):
            raise bad()
        if value in rule.also:
            return
        if rule.choices:
            if not any(math.isclose(value, c, abs_tol=1e-9) for c in rule.choices):
                raise bad()
        elif _below(value, rule.lo, rule.lo_open) or _below(-value, _neg(rule.hi), rule.hi_open):
            raise bad()
    elif rule.kind == "bool":
        if not isinstance(value, bool):
            raise bad()
    elif rule.kind == "str":
        if not isinstance(value, str) or (rule.nonempty and not value.strip()):
            raise bad()
        if rule.choices and value not in rule.choices:
            raise bad()
    elif rule.kind == "list":
        if not isinstance(value, list | tuple) or (rule.nonempty and not value):
            raise bad()
        if rule.items is not None:
            for i, item in enumerate(value):
                check_value(f"{key}[{i}]", item, rule.items)
    elif rule.kind == "dict":
        if not isinstance(value, dict):
            raise bad()
    if rule.check is not None:
        rule.check(key, value)
