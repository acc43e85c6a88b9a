"""Config composition: Hydra overrides in, validated typed specs out.

The schema is the dataclasses of `navtuner_cli.spec` plus the orchestration
sections (executor, sweep, paths), registered in Hydra's ConfigStore so an
unknown key or a wrong type fails with a one-line `NavTunerError` naming it.

Every value's type and range is then checked against one table, `RULES` (one
entry per schema field; a test keeps the two in step), whenever a config is
composed and whenever an episode spec is made from one: the same check for
every command and for every cell of a sweep, before anything is written. Each
rule also says what its value means and its unit, which is what `navtuner config
describe` prints; the groups, presets and keys for a reader (and for shell
completion) are at the end.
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
    axes: dict[str, Any] = field(default_factory=dict)  # extra sweep axes of every trial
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
        if ov.startswith(("sweep.axes=", "sweep.axes.", "static.axes=", "static.axes.")):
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
    (it raises NavTunerError); `items` is the rule of each element of a list.
    `doc` and `unit` say what the value means (`navtuner config describe`)."""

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
    doc: str = ""
    unit: str = ""

    def about(self, doc: str, unit: str = "") -> Rule:
        """This rule with what its value means and its unit ("" for none)."""
        return dataclasses.replace(self, doc=doc, unit=unit)

    def type_name(self) -> str:
        """The value's type as a reader writes it: "int", "float or null", "list of str"."""
        name = self.kind
        if self.kind == "list" and self.items is not None:
            name = f"list of {self.items.type_name()}"
        return name + (" or null" if self.null else "")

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


def _indices(key: str, value) -> None:
    if not all(_is_count(i) and i >= 0 for i in value):
        raise NavTunerError(f"{key} must hold world indices >= 0, got {list(value)!r}")
    _once_each(key, value, "world index")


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
    tuner's values are (`params.validate`); units from `params.UNITS`."""
    from navtuner_cli import params as P

    what = {
        "max_depth": "egocircle radius and local look-ahead",
        "planner_frequency": "global replanning rate",
        "selection_cost_hysteresis": "cost factor of the followed candidate",
        "switching_blocking_period": "least time between two switches of candidate class",
        "selection_prefer_initial_plan": "cost factor of the global-plan class",
        "inflation_dist": "range of the optimiser's soft obstacle penalty",
        "feasibility_check_no_poses": "poses of the chosen band checked for collision",
    }
    return {
        f"planner.{n}": (Int if n == "feasibility_check_no_poses" else Real)(
            min(P.BINS[n]), max(P.BINS[n])
        ).about(
            f"{P.SYMBOLS[n]}, tunable: {what[n]}; bins " + ", ".join(f"{b:g}" for b in P.BINS[n]),
            P.UNITS[n],
        )
        for n in P.NAMES
    }


def _world_rules() -> dict[str, Rule]:
    """Rules of the world, its obstacles and the episode seed."""
    from navtuner_cli.worlds.base import OBSTACLE_TYPES, RHO_VALUES

    rho = OneOf(*RHO_VALUES, kind="float")
    return {
        "seed": Int(0).about("the episode's seed: obstacles, start and goal"),
        "world.name": Rule("str", nonempty=True).about(
            "the world, recorded in results (set by the world preset)"
        ),
        "world.layout": Int(0).about("maze wall configuration; 0 is the training maze"),
        "world.size": POS.about("maze side", "m"),
        "world.block": POS.about("wall block side", "m"),
        "world.maze_cells": COUNT.about("maze cells per side before upsampling to blocks"),
        "world.holes": Real(0.0, 1.0, null=True).about(
            "share of the interior wall blocks removed; null: from obstacles.rho"
        ),
        "world.max_obstacles": Int(0).about("the world's 100 % obstacle quantity"),
        "world.data": TEXT.about("data file of a fixed world (conf/world/data); empty: the maze"),
        "world.resolution": Real(gt=0.0, hi=1.0).about("occupancy grid and costmap cell", "m"),
        # its upper end is the data's: worlds.barn.load_world
        "world.index": Int(0).about("which world of a multi-world data file (BARN: 0-299)"),
        "world.start_jitter": NONNEG.about(
            "start position jitter drawn from the seed (BARN's runs; elsewhere a perturbation)", "m"
        ),
        "world.yaw_jitter": Real(0.0, 180.0).about(
            "start heading jitter drawn from the seed", "deg"
        ),
        "obstacles.count": Int(0, null=True).about(
            "exact number of obstacles; null: obstacles.fraction"
        ),
        "obstacles.fraction": FRACTION.about("obstacle quantity, a share of world.max_obstacles"),
        "obstacles.rho": rho.about("least distance between obstacles (uniform placement)", "m"),
        "obstacles.placement": OneOf("uniform", "nonuniform").about(
            "uniform: one rho everywhere; nonuniform: a rho drawn per region"
        ),
        "obstacles.regions": COUNT.about("nonuniform: regions per side (5: 5 x 5)"),
        "obstacles.types": Rule("list", nonempty=True, items=OneOf(*OBSTACLE_TYPES)).about(
            "obstacle shapes, one drawn per obstacle"
        ),
        "obstacles.strict": FLAG.about("too few obstacles placed is an error, not a shortfall"),
        "obstacles.max_tries": COUNT.about("rejection-sampling budget (per region if nonuniform)"),
        "obstacles.clearance": NONNEG.about("keep-out radius around start and goal", "m"),
    }


def _robot_rules() -> dict[str, Rule]:
    """Rules of the robot and its depth sensor."""
    return {
        "robot.mode": OneOf("kinematic", "dynamic").about(
            "kinematic: unicycle kinematics; dynamic: pybullet physics on driven wheels"
        ),
        "robot.radius": POS.about("footprint radius (Kobuki)", "m"),
        "robot.height": POS.about("body height", "m"),
        "robot.max_v": POS.about("forward speed limit", "m/s"),
        "robot.min_v": Real(hi=0.0).about("reverse speed limit", "m/s"),
        "robot.max_w": POS.about("turn rate limit", "rad/s"),
        "robot.acc_v": POS.about("linear acceleration limit", "m/s^2"),
        "robot.acc_w": POS.about("angular acceleration limit", "rad/s^2"),
        "robot.dt": Real(gt=0.0, hi=0.2).about(  # at most one local planning period
            "integration step, at most one local planning period", "s"
        ),
        "robot.sensor_height": POS.about("depth sensor height above the floor", "m"),
        "robot.wheel_radius": POS.about("dynamic mode: wheel radius", "m"),
        "robot.wheel_separation": POS.about("dynamic mode: distance between the wheels", "m"),
        "robot.mass": POS.about("dynamic mode: the whole robot", "kg"),
        "sensor.fov_deg": Real(gt=0.0, hi=360.0).about("horizontal field of view", "deg"),
        "sensor.rays": COUNT.about("columns of the depth scan"),
        "sensor.range_min": NONNEG.about("nearest distance sensed", "m"),
        "sensor.range_max": POS.about(
            "usable range; a ray without a return reads range_max + 1", "m"
        ),
        "sensor.clip": POS.about("hard clip of the sensor", "m"),
        "sensor.raycast": OneOf("compiled", "pybullet").about(
            "compiled: planar rays against the solids' footprints; pybullet: its ray test on "
            "the world mesh (about 10x slower)"
        ),
    }


def _planner_rules() -> dict[str, Rule]:
    """Rules of the navigation stack."""
    return {
        **_tunable_rules(),
        "planner.min_obstacle_dist": NONNEG.about("obstacle distance the optimiser keeps", "m"),
        "planner.local_rate": POS.about("local planning rate", "Hz"),
        "planner.egocircle_bins": Int(8).about("angular bins of the egocircle"),
        "planner.goal_tolerance": POS.about("distance to the goal that counts as arrived", "m"),
        "planner.egocircle_points_per_bin": COUNT.about("nearest points kept per egocircle bin"),
        "planner.gap_max_width": Real(gt=0.0, hi=2 * math.pi).about("wider gaps are split", "rad"),
        "planner.band_spacing": POS.about(
            "pose spacing of a band (TEB dt_ref 0.3 s at max_v)", "m"
        ),
        "planner.max_band_poses": Int(2).about("poses of a candidate band at most"),
        "planner.optimisation_iterations": Int(0).about("band optimiser iterations per cycle"),
        "planner.max_step": POS.about("per-iteration cap of a pose's displacement", "m"),
        "planner.weight_time": NONNEG.about("optimiser weight of the band's time"),
        "planner.weight_obstacle": NONNEG.about(
            "optimiser weight of obstacle distance below min_obstacle_dist"
        ),
        "planner.weight_inflation": NONNEG.about(
            "optimiser weight of obstacle distance below inflation_dist"
        ),
        "planner.weight_kinematics_nh": NONNEG.about(
            "optimiser weight of the non-holonomic constraint"
        ),
        "planner.selection_obst_cost_scale": NONNEG.about(
            "weight of the obstacle costs in a candidate's selection cost"
        ),
        "planner.class_match_margin": Int(0).about(
            "a gap keeps the previous cycle's class whose goal lies this near", "bins"
        ),
        "planner.hash_cell": POS.about("obstacle lookup grid cell", "m"),
        "planner.costmap_inflation_radius": NONNEG.about(
            "the inflation cost decays to zero at this distance", "m"
        ),
        "planner.costmap_cost_scaling": NONNEG.about(
            "exponential decay rate of the inflation cost", "1/m"
        ),
        "planner.unreachable_end_penalty": NONNEG.about(
            "cost-to-go allowance for a band ending on an inscribed cell", "m"
        ),
        "planner.static_in_egocircle": FLAG.about(
            "map obstacles near the robot join the egocircle"
        ),
        "planner.turn_lookahead": POS.about("band point that decides a turn in place", "m"),
        "planner.turn_speed_floor": FRACTION.about("share of max_v allowed at the full turn rate"),
        "planner.footprint_padding": NONNEG.about(
            "added to the robot radius in the feasibility check", "m"
        ),
        "planner.footprint_model": OneOf("point", "circular").about(
            "where TEB's obstacle distances start: the robot's centre or its circle"
        ),
        "planner.blocked_replan_range": Real(0.0, also=(-1.0,)).about(
            "a newly sensed blockage this near on the path replans at once; -1: d_LA, 0: never",
            "m",
        ),
        "planner.recovery_after": NONNEG.about("infeasible this long: rotate in place", "s"),
        "planner.recovery_turn_rate": NONNEG.about("turn rate of the recovery", "rad/s"),
        "planner.recovery_speed": NONNEG.about(
            "forward escape speed from an obstacle behind", "m/s"
        ),
    }


def _tuner_rules() -> dict[str, Rule]:
    """Rules of the tuner, its supervised fitting and its DQN training."""
    from navtuner_cli import params as P
    from navtuner_cli.vocab import ARCHS, INITS, LIBRARY_SPACE, OBSERVATIONS, TUNER_KINDS

    return {
        "tuner.name": NAME.about("preset name, recorded in results and naming its models"),
        "tuner.kind": OneOf(*TUNER_KINDS).about("how the tuner picks the parameters"),
        "tuner.arch": OneOf(*ARCHS).about("network trunk of a supervised or DQN tuner"),
        "tuner.space": OneOf(*P.SPACES, LIBRARY_SPACE).about(
            "parameters tuned: 2d (d_LA, f_GP), 7d (all seven), or library (dqn: one "
            "action per member of tuner.library)"
        ),
        "tuner.library": TEXT.about(
            "dqn with space library: the library.json (navtuner library build) whose "
            "members it picks among; a trained model keeps its own copy"
        ),
        "tuner.init": OneOf(*INITS).about("dqn: from scratch, or warm (best-value cloning first)"),
        "tuner.model": TEXT.about("path of a trained model; empty: the newest of this name"),
        "tuner.best_values": TEXT.about(
            "best_values.json (oracle) or static_best.json (static); empty: the newest"
        ),
        "tuner.observation": OneOf(*OBSERVATIONS).about("what the network sees"),
        "tuner.params": Rule("dict", check=_fixed_params).about(
            "fixed tuner: parameter values replacing the planner's, e.g. max_depth: 2.0"
        ),
        "tuner.hidden": Rule("list", items=COUNT).about("mlp / cnn trunk widths"),
        "tuner.supervised.epochs": COUNT.about("training epochs"),
        "tuner.supervised.lr": POS.about("learning rate"),
        "tuner.supervised.optimizer": OneOf("adam", "sgd").about("optimiser (the paper: sgd)"),
        "tuner.supervised.momentum": Real(0.0, lt=1.0).about("sgd only: momentum"),
        "tuner.supervised.weight_decay": NONNEG.about("L2 weight decay"),
        "tuner.supervised.batch_size": COUNT.about("samples per gradient step"),
        "tuner.supervised.val_fraction": Real(0.0, lt=1.0).about(
            "held-out share of the samples, split by seed"
        ),
        "tuner.supervised.patience": Int(1, null=True).about(  # null: no early stopping
            "stop after this many epochs without a better validation loss; null: never"
        ),
        "tuner.supervised.min_delta": NONNEG.about(
            "least drop of the validation loss that counts as better"
        ),
        "tuner.dqn.lr": POS.about("Adam learning rate"),
        "tuner.dqn.gamma": FRACTION.about("discount factor per tuner step"),
        "tuner.dqn.buffer_size": COUNT.about("replay capacity", "transitions"),
        "tuner.dqn.batch_size": COUNT.about("transitions per gradient update"),
        "tuner.dqn.target_sync": COUNT.about("gradient updates between target-network copies"),
        "tuner.dqn.learning_starts": Int(0).about(
            "transitions stored before the first update", "transitions"
        ),
        "tuner.dqn.train_every": COUNT.about("environment steps per gradient update"),
        "tuner.dqn.grad_clip": POS.about("largest global gradient norm"),
        "tuner.dqn.huber_delta": POS.about("Huber loss threshold"),
        "tuner.dqn.reward_scale": POS.about("rewards are multiplied by this in the TD target"),
        "tuner.dqn.eps_start": FRACTION.about("exploration epsilon at the start"),
        "tuner.dqn.eps_end": FRACTION.about("exploration epsilon after the decay"),
        "tuner.dqn.n_step": COUNT.about("rewards summed into one TD target (1: one-step)"),
        "tuner.dqn.eps_fraction": FRACTION.about("share of the rollouts over which epsilon decays"),
        "tuner.dqn.eps_schedule": OneOf("linear", "exponential").about("shape of epsilon's decay"),
        "tuner.dqn.rollouts": COUNT.about("training episodes in total", "episodes"),
        "tuner.dqn.warm_rollouts": Int(0).about(
            "init=warm: the first rollouts clone the best values", "episodes"
        ),
        "tuner.dqn.checkpoint_every": COUNT.about("rollouts between checkpoints", "episodes"),
        "tuner.dqn.actors": COUNT.about("parallel rollout processes (1: in the learner's)"),
        "tuner.dqn.episode_timeout": POS.about("training episode time limit", "s"),
        "tuner.dqn.no_progress_timeout": NONNEG.about(
            "a training rollout this long without progress ends as stuck", "s"
        ),
        "tuner.dqn.eval_every": Int(0).about(
            "rollouts between greedy-policy snapshots (0: none)", "episodes"
        ),
        "tuner.dqn.eval_episodes": COUNT.about(
            "held-out training-distribution episodes per snapshot", "episodes"
        ),
        "tuner.dqn.eval_seed_start": Int(0, 2**30 - 1).about("first seed of the snapshots"),
        "tuner.dqn.train_seed": Int(0, 2**30 - 1, null=True).about(
            "the training's seed (worlds, exploration, network); null: seed"
        ),
        "tuner.dqn.world_indices": Rule("list", check=_indices).about(
            "world indices the training cycles through, rollout i in entry i mod n "
            "(BARN's training worlds); []: world.index"
        ),
    }


def _orchestration_rules() -> dict[str, Rule]:
    """Rules of the episode limits and the jobs around episodes: executor, sweep,
    paths, collection, static search."""
    from navtuner_cli.worlds.base import RHO_VALUES

    rho = OneOf(*RHO_VALUES, kind="float")
    return {
        "episode.timeout": POS.about("simulated time limit of an episode", "s"),
        "episode.tuner_period": POS.about("tuner call period; first call at one period", "s"),
        "episode.no_progress_timeout": NONNEG.about(
            "this long without progress ends as stuck; 0: never", "s"
        ),
        "episode.record_trace": FLAG.about("keep the driven path and the parameter trace"),
        "episode.clock_start_distance": NONNEG.about(
            "BARN's clock: the run's time starts once the robot is this far from its start", "m"
        ),
        "executor.kind": OneOf("local", "dask").about(
            "local: processes on this machine; dask: a dask.distributed cluster"
        ),
        "executor.n_jobs": Int(0).about("local: worker processes; 0: all cores"),
        "executor.backend": OneOf("loky", "multiprocessing").about("local: joblib backend"),
        "executor.address": TEXT.about("dask: scheduler address, tcp://HOST:PORT"),
        "executor.connect_timeout": POS.about("dask: time to wait for the scheduler", "s"),
        "sweep.name": NAME.about("run folder runs/<name>/"),
        "sweep.axes": Rule("dict").about(  # keys and values: grid.axes_of / grid.expand
            "grid axes: a key or preset group, and its list of values"
        ),
        "sweep.seeds": Rule("any").about(  # a count or a list: grid.seeds_of
            "seeds per cell: a count (from seed_start) or a list"
        ),
        "sweep.seed_start": Int(0).about("first seed when seeds is a count"),
        "sweep.episode_fn": Rule("str", nonempty=True).about(  # importable: executors.resolve_fn
            "episode function, module:function"
        ),
        "paths.runs_dir": Rule("str", nonempty=True).about("folder of the run folders"),
        "paths.shipped": FLAG.about("a tuner with no file of its own uses the one shipped"),
        "paths.study": TEXT.about("id of the study this config runs in; empty: none"),
        "collect.name": NAME.about("run folder runs/<name>/"),
        "collect.parameters": Rule("list", nonempty=True).about(  # collect.collect_settings
            "parameters swept over their bins"
        ),
        "collect.rhos": Rule("list", nonempty=True, items=rho).about(
            "obstacle spacings collected", "m"
        ),
        "collect.runs": COUNT.about("episodes (seeds) per (parameter, rho, bin) cell"),
        "collect.seed_start": Int(0).about("first seed"),
        "collect.obstacles": COUNT.about("obstacles requested per episode"),
        "collect.timeout": Real(gt=0.0, null=True).about(
            "episode time limit; null: episode.timeout", "s"
        ),
        "collect.bins": Rule("dict").about(  # per parameter a subset of its bins
            "per parameter: the subset of its bins collected"
        ),
        "collect.episode_fn": Rule("str", nonempty=True).about("episode function, module:function"),
        "static.name": NAME.about("run folder runs/<name>/"),
        "static.space": OneOf("2d", "7d").about("parameters searched, on their bins"),
        "static.trials": COUNT.about("trials per study (a rerun with more continues it)"),
        "static.batch": COUNT.about("trials evaluated together on the executor"),
        "static.seeds": Rule("any", check=_seed_count_or_list).about(
            "training seeds of every trial: a count (from seed_start) or a list"
        ),
        "static.seed_start": Int(0).about("first seed when seeds is a count"),
        "static.per": OneOf("level", "world").about(
            "one study per (world, level), or one per world"
        ),
        "static.worlds": Rule("list", nonempty=True, check=_known_worlds).about("worlds searched"),
        "static.levels": Rule("list", nonempty=True, check=_fractions).about(
            "obstacle fractions searched"
        ),
        "static.axes": Rule("dict").about(
            "extra sweep axes every trial runs over, e.g. {world.index: [...]} (BARN's training worlds)"
        ),
        "static.sampler_seed": Int().about("TPE sampler seed"),
        "static.startup": Int(1, null=True).about(
            "random trials before TPE models; null: min(10, trials // 3)"
        ),
        "static.timeout": Real(gt=0.0, null=True).about(
            "episode time limit; null: episode.timeout", "s"
        ),
        "static.episode_fn": Rule("str", nonempty=True).about("episode function, module:function"),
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


# --- what the config holds, for a reader: groups, presets, keys ---------------------------


@dataclass(frozen=True)
class Preset:
    name: str  # conf/<group>/<name>.yaml
    description: str  # the file's first comment line; "" if it has none


@dataclass(frozen=True)
class Group:
    name: str
    default: str | None  # the preset the root config selects; None: none (optional group)
    presets: tuple[Preset, ...]


def config_groups() -> list[Group]:
    """The config groups the root config's defaults list selects, in its order, each
    with its presets (conf/<group>/*.yaml); conf/hydra and conf/reproduce are not
    among them (Hydra's own settings, the scales `navtuner reproduce` reads)."""
    from omegaconf import OmegaConf

    root = OmegaConf.to_container(OmegaConf.load(conf_dir() / "config.yaml"))
    groups = []
    for entry in root.get("defaults", []):
        if not isinstance(entry, dict):
            continue  # the schema, _self_
        ((head, default),) = entry.items()
        name = head.split()[-1].split("@", 1)[0]  # "optional experiment", "world@x"
        files = sorted((conf_dir() / name).glob("*.yaml"))
        presets = tuple(Preset(f.stem, first_comment(f)) for f in files)
        groups.append(Group(name, default, presets))
    return groups


def config_group(name: str) -> Group:
    """One group of `config_groups()`; an unknown name is a NavTunerError naming the
    nearest ones."""
    groups = {g.name: g for g in config_groups()}
    if name not in groups:
        raise NavTunerError(f"unknown config group {name!r}; {_did_you_mean(name, list(groups))}")
    return groups[name]


def first_comment(path: Path) -> str:
    """The first line of the comment a YAML file opens with (Hydra's `@package`
    directive skipped); "" if the file opens with no comment."""
    for line in path.read_text().splitlines():
        text = line.strip()
        if not text:
            continue
        if not text.startswith("#"):
            return ""
        text = text.lstrip("#").strip()
        if text and not text.startswith("@package"):
            return text
    return ""


@dataclass(frozen=True)
class KeyDoc:
    key: str  # dotted key
    rule: Rule  # its rule: type, range or choices, unit, description
    value: Any  # its value in the composed config


def key_docs(key: str, overrides: list[str] | tuple[str, ...] = ()) -> list[KeyDoc]:
    """The key, or every key of a section (`tuner.dqn`), with its rule and its value in
    the config composed with `overrides`. An unknown key is a NavTunerError naming the
    nearest known ones."""
    key = key.rstrip(".")  # a section as completion writes it: tuner.dqn.
    table = rules()
    found = [k for k in table if k == key or k.startswith(key + ".")]
    if not key or not found:
        raise NavTunerError(f"unknown config key {key!r}; {_did_you_mean(key, _names())}")
    from omegaconf import OmegaConf

    data = OmegaConf.to_container(compose(overrides), resolve=True)
    found = list(_keys_in_order(data, set(found)))  # as the config lists them
    return [KeyDoc(k, table[k], _lookup(data, k)) for k in found]


def _keys_in_order(node: dict, keys: set[str], prefix: str = "") -> Iterable[str]:
    """The `keys` found in the nested dict `node`, in its order."""
    for name, value in node.items():
        key = prefix + name
        if key in keys:
            yield key
        elif isinstance(value, dict):
            yield from _keys_in_order(value, keys, key + ".")


def config_yaml(overrides: list[str] | tuple[str, ...] = (), key: str = "") -> str:
    """The config composed with `overrides` as YAML, the whole of it or the key or section
    `key` (an unknown one is a NavTunerError naming the nearest known ones)."""
    from omegaconf import OmegaConf

    data = OmegaConf.to_container(compose(overrides), resolve=True)
    key = key.rstrip(".")
    if key:
        node = data
        for part in key.split("."):
            if not isinstance(node, dict) or part not in node:
                raise NavTunerError(f"unknown config key {key!r}; {_did_you_mean(key, _names())}")
            node = node[part]
        data = {key: node}
    return OmegaConf.to_yaml(OmegaConf.create(data))


def _names() -> list[str]:
    """Every key of the rule table and every section above one (`tuner`, `tuner.dqn`)."""
    names = dict.fromkeys(
        ".".join(k.split(".")[:i]) for k in rules() for i in range(1, k.count(".") + 2)
    )
    return list(names)


def _did_you_mean(name: str, known: list[str]) -> str:
    """ "did you mean A, B?" with the known names nearest `name`, else those nearest by
    their last dotted part (`rollouts` finds `tuner.dqn.rollouts`), else the top-level
    names."""
    import difflib

    by_tail: dict[str, list[str]] = {}
    for k in known:
        by_tail.setdefault(k.rsplit(".", 1)[-1], []).append(k)
    tail = name.rsplit(".", 1)[-1]
    for cutoff in (0.8, 0.6):
        near = difflib.get_close_matches(name, known, n=3, cutoff=cutoff)
        for t in [] if near else difflib.get_close_matches(tail, list(by_tail), n=3, cutoff=cutoff):
            near += by_tail[t]
        if near:
            return f"did you mean {', '.join(near[:4])}?"
    return f"known: {', '.join(k for k in known if '.' not in k)}"


def override_completions(incomplete: str) -> list[tuple[str, str]]:
    """What may complete `incomplete` into a Hydra override, each with a one-line help:
    group names (`tuner=`) and keys one dotted level at a time (`tuner.`, then
    `tuner.dqn.rollouts=`); after `group=` its presets, after `key=` its choices.
    Hydra's `+`, `++` and `~` prefixes are kept."""
    rest = incomplete.lstrip("+~")
    prefix = incomplete[: len(incomplete) - len(rest)]
    groups = {g.name: g for g in config_groups()}
    if "=" in rest:
        name, value = rest.split("=", 1)
        if name in groups:
            options = [(p.name, p.description) for p in groups[name].presets]
        elif name in rules():
            rule = rules()[name]
            choices = ("true", "false") if rule.kind == "bool" else rule.choices
            options = [(_num(c), "") for c in choices]
        else:
            options = []
        return [(f"{prefix}{name}={o}", h) for o, h in options if o.startswith(value)]
    out = [
        (f"{prefix}{g.name}=", f"{len(g.presets)} presets, default {g.default or 'none'}")
        for g in groups.values()
        if g.name.startswith(rest)
    ]
    for head, rule in _next_level(rest):
        out.append((f"{prefix}{head}=", rule.doc) if rule else (f"{prefix}{head}.", "section"))
    return out


def key_completions(incomplete: str) -> list[tuple[str, str]]:
    """The keys (`tuner.dqn.rollouts`) and sections (`tuner.dqn.`) that complete
    `incomplete`, one dotted level at a time, each with a one-line help."""
    return [(h, rule.doc) if rule else (f"{h}.", "section") for h, rule in _next_level(incomplete)]


def _next_level(typed: str) -> list[tuple[str, Rule | None]]:
    """The keys and sections one dotted level below `typed` that start with it: a key
    with its rule, a section with None."""
    depth = typed.count(".") + 1
    out: dict[str, Rule | None] = {}
    for key, rule in rules().items():
        if key.startswith(typed):
            head = ".".join(key.split(".")[:depth])
            out.setdefault(head, rule if head == key else None)
    return list(out.items())
