"""Every option of every config group composes and validates; bad overrides are one-line errors."""

from __future__ import annotations

import pytest

from navtuner_cli.config import compose, conf_dir, episode_spec, refuse_owned, to_object
from navtuner_cli.errors import NavTunerError
from navtuner_cli.spec import EpisodeSpec

# conf/reproduce holds the scales `navtuner reproduce` reads (stage overrides), not a group.
GROUPS = sorted(p.name for p in conf_dir().iterdir() if p.is_dir() and p.name not in {"hydra", "reproduce"})
OPTIONS = [(g, p.stem) for g in GROUPS for p in sorted((conf_dir() / g).glob("*.yaml"))]
LAUNCHERS = sorted(
    {p.stem for p in (conf_dir() / "hydra" / "launcher").glob("*.yaml")}
    | {"basic", "joblib", "submitit_local", "submitit_slurm"}
)


def test_every_group_has_options():
    assert {"world", "obstacles", "robot", "sensor", "planner", "tuner", "episode"} <= set(GROUPS)
    assert {"executor", "sweep", "experiment"} <= set(GROUPS)
    assert {g for g, _ in OPTIONS} == set(GROUPS)


@pytest.mark.parametrize(("group", "option"), OPTIONS, ids=[f"{g}={o}" for g, o in OPTIONS])
def test_option_composes(group, option):
    cfg = compose([f"{group}={option}"])
    obj = to_object(cfg)
    spec = episode_spec(obj)
    # Workers rebuild the spec from a plain dict; the rebuilt one is the same episode.
    assert EpisodeSpec.from_dict(spec.to_dict()).key() == spec.key()
    if group == "experiment":
        assert cfg.sweep.name == option  # presets name their sweep after themselves
    elif group in ("world", "tuner"):
        assert getattr(spec, group).name  # recorded in results


@pytest.mark.parametrize("launcher", LAUNCHERS)
def test_launcher_options_compose(launcher):
    compose([f"hydra/launcher={launcher}"])


def test_dask_executor_and_sweep_fields():
    cfg = compose(["executor=dask", "executor.address=tcp://10.0.0.1:8786"])
    assert (cfg.executor.kind, cfg.executor.address) == ("dask", "tcp://10.0.0.1:8786")
    cfg = compose(["sweep.axes={world: [maze], obstacles.fraction: [0, 0.5]}", "sweep.seeds=[3, 4]"])
    assert dict(cfg.sweep.axes) == {"world": ["maze"], "obstacles.fraction": [0, 0.5]}
    assert list(cfg.sweep.seeds) == [3, 4]


@pytest.mark.parametrize(
    ("override", "names"),
    [
        ("obstacles.fractoin=0.5", "fractoin"),
        ("executor.n_jobs=many", "executor.n_jobs"),
        ("sweep.seed_start=x", "sweep.seed_start"),
        ("world=atlantis", "world/atlantis"),
        ("nosuchkey=1", "nosuchkey"),
    ],
)
def test_bad_override_is_one_line_naming_the_key(override, names):
    with pytest.raises(NavTunerError) as err:
        compose([override])
    assert names in str(err.value) and "\n" not in str(err.value)


def test_fixed_tuner_parameters_set_without_a_plus():
    from navtuner_cli.config import load_spec

    spec = load_spec(["tuner.params.max_depth=1.5", "tuner.params.planner_frequency=0.25"])
    assert spec.tuner.params == {"max_depth": 1.5, "planner_frequency": 0.25}


def _schema_keys(cls, prefix: str = "") -> set[str]:
    import dataclasses
    import typing

    keys = set()
    hints = typing.get_type_hints(cls)
    for f in dataclasses.fields(cls):
        t = hints[f.name]
        if dataclasses.is_dataclass(t):
            keys |= _schema_keys(t, f"{prefix}{f.name}.")
        else:
            keys.add(f"{prefix}{f.name}")
    return keys


def test_every_schema_value_has_exactly_one_rule():
    from navtuner_cli.config import NavTunerConfig, rules

    assert _schema_keys(NavTunerConfig) == set(rules())


@pytest.mark.parametrize(
    ("override", "message"),
    [
        ("obstacles.fraction=-0.5", "obstacles.fraction must be in [0, 1], got -0.5"),
        ("episode.timeout=0", "episode.timeout must be > 0, got 0.0"),
        ("episode.timeout=-3", "episode.timeout must be > 0"),
        ("episode.timeout=nan", "episode.timeout must be > 0, got nan"),
        ("tuner.params.feasibility_check_no_poses=2.5", "must be an integer, got 2.5"),
        ("tuner.params.max_depth=abc", "max_depth must be a number"),
        ("tuner.params.max_depth=9.0", "max_depth=9.0 is outside its range"),
        ("planner.max_depth=0.5", "planner.max_depth must be in [1, 5.5]"),
        ("obstacles.rho=0.9", "obstacles.rho must be one of 0.75, 1.0, 1.25, 1.5"),
        ("obstacles.types=[]", "obstacles.types must be a non-empty list"),
        ("obstacles.types=[cylinder_r015,boulder]", "obstacles.types[1] must be one of"),
        ("robot.mode=flying", "robot.mode must be one of kinematic, dynamic"),
        ("robot.dt=0.5", "robot.dt must be in (0, 0.2]"),
        ("robot.min_v=0.1", "robot.min_v must be <= 0"),
        ("sensor.rays=0", "sensor.rays must be an integer >= 1"),
        ("sensor.range_min=6.0", "sensor.range_min must be < sensor.range_max"),
        ("planner.blocked_replan_range=-0.5", "must be -1 or >= 0"),
        ("planner.footprint_model=square", "planner.footprint_model must be one of"),
        ("planner.turn_speed_floor=1.5", "planner.turn_speed_floor must be in [0, 1]"),
        ("seed=-1", "seed must be an integer >= 0"),
        ("tuner.name=a/b", "bad tuner.name 'a/b'"),
        ("tuner.kind=psychic", "tuner.kind must be one of"),
        ("tuner.dqn.gamma=1.5", "tuner.dqn.gamma must be in [0, 1]"),
        ("tuner.supervised.val_fraction=1.0", "val_fraction must be in [0, 1)"),
        ("tuner.supervised.patience=0", "tuner.supervised.patience must be an integer >= 1 or null"),
        ("tuner.supervised.patience=2.5", "patience=2.5: Value '2.5' of type 'float' could not be"),
        ("tuner.supervised.min_delta=-0.1", "tuner.supervised.min_delta must be >= 0"),
        ("executor.n_jobs=-1", "executor.n_jobs must be an integer >= 0"),
        ("executor.connect_timeout=0", "executor.connect_timeout must be > 0"),
        ("sweep.seed_start=-5", "sweep.seed_start must be an integer >= 0"),
        ("world.holes=2.0", "world.holes must be in [0, 1] or null"),
        ("collect.timeout=-1", "collect.timeout must be > 0 or null"),
    ],
)
def test_out_of_range_values_are_refused_naming_key_rule_and_value(override, message):
    with pytest.raises(NavTunerError) as err:
        episode_spec(compose([override]))
    assert message in str(err.value) and "\n" not in str(err.value)


@pytest.mark.parametrize(
    "override",
    [
        "planner.blocked_replan_range=-1",
        "planner.blocked_replan_range=2.5",
        "episode.timeout=0.5",
        "obstacles.rho=1.25",
        "world.holes=null",
        "tuner.supervised.patience=null",
        "tuner.supervised.patience=1",
        "tuner.supervised.min_delta=0",
        "tuner.params.feasibility_check_no_poses=10",
        "tuner.params.feasibility_check_no_poses=10.0",
        "robot.min_v=0",
    ],
)
def test_values_at_the_edges_of_their_rules_pass(override):
    episode_spec(compose([override]))


def _typed(cfg, key: str):
    node = to_object(cfg)
    for part in key.split("."):
        node = node[part] if isinstance(node, dict) else getattr(node, part)
    return node


# (key, value at the edge of its rule, that value as the typed config holds it,
# one step past the edge, the error for that step up to the value it names).
EDGES = [
    ("obstacles.fraction", "1", 1.0, "1.000001", "obstacles.fraction must be in [0, 1]"),
    ("obstacles.fraction", "0", 0.0, "-0.000001", "obstacles.fraction must be in [0, 1]"),
    ("planner.max_depth", "5.5", 5.5, "5.500001", "planner.max_depth must be in [1, 5.5]"),
    ("planner.max_depth", "1", 1.0, "0.999999", "planner.max_depth must be in [1, 5.5]"),
    ("planner.feasibility_check_no_poses", "20", 20, "21",
     "planner.feasibility_check_no_poses must be an integer in [1, 20]"),
    ("planner.feasibility_check_no_poses", "1", 1, "0",
     "planner.feasibility_check_no_poses must be an integer in [1, 20]"),
    ("planner.blocked_replan_range", "0", 0.0, "-0.000001",
     "planner.blocked_replan_range must be -1 or >= 0"),
    ("robot.dt", "0.2", 0.2, "0.200001", "robot.dt must be in (0, 0.2]"),
    ("robot.min_v", "0", 0.0, "0.000001", "robot.min_v must be <= 0"),
    ("sensor.rays", "1", 1, "0", "sensor.rays must be an integer >= 1"),
    ("obstacles.count", "0", 0, "-1", "obstacles.count must be an integer >= 0 or null"),
    ("world.holes", "1", 1.0, "1.000001", "world.holes must be in [0, 1] or null"),
    ("tuner.dqn.gamma", "1", 1.0, "1.000001", "tuner.dqn.gamma must be in [0, 1]"),
    ("tuner.supervised.val_fraction", "0.999999", 0.999999, "1",
     "tuner.supervised.val_fraction must be in [0, 1)"),
    ("tuner.supervised.patience", "1", 1, "0",
     "tuner.supervised.patience must be an integer >= 1 or null"),
    ("episode.timeout", "1e-06", 1e-6, "0", "episode.timeout must be > 0"),
    ("seed", "0", 0, "-1", "seed must be an integer >= 0"),
    ("executor.n_jobs", "0", 0, "-1", "executor.n_jobs must be an integer >= 0"),
    ("sweep.seed_start", "0", 0, "-1", "sweep.seed_start must be an integer >= 0"),
]  # fmt: skip


@pytest.mark.parametrize(
    ("key", "edge", "typed", "past", "message"), EDGES, ids=[f"{e[0]}={e[1]}" for e in EDGES]
)
def test_an_edge_value_keeps_its_value_and_type_and_one_step_past_is_refused(
    key, edge, typed, past, message
):
    cfg = compose([f"{key}={edge}"])
    episode_spec(cfg)
    value = _typed(cfg, key)
    assert value == typed and type(value) is type(typed), (value, type(value))
    head = key.split(".", 1)[0]
    if head in EpisodeSpec.__dataclass_fields__:  # the spec a worker runs holds it too
        spec = episode_spec(cfg)
        value = spec.to_dict()
        for part in key.split("."):
            value = value[part]
        assert value == typed and type(value) is type(typed), (value, type(value))
    with pytest.raises(NavTunerError) as err:
        episode_spec(compose([f"{key}={past}"]))
    refused = type(typed)(float(past))  # as the typed config holds the refused value
    assert str(err.value) == f"{message}, got {refused!r}"  # one line, naming rule and value


def test_episode_specs_are_checked_as_they_are_made():
    """A spec made from a config changed after composing (as a sweep cell is) is checked
    too: the rules do not depend on having gone through `compose`."""
    from omegaconf import OmegaConf

    cfg = compose([], resolve=False)
    OmegaConf.update(cfg, "obstacles.fraction", 1.5)
    with pytest.raises(NavTunerError, match=r"obstacles.fraction must be in \[0, 1\], got 1.5"):
        episode_spec(cfg)


def test_refuse_owned_names_the_first_owned_key():
    prefixes, keys, message = ("tuner", "seed"), ("obstacles.rho",), "`x` sets {key} itself"
    refuse_owned(["world=maze", "obstacles.fraction=0.5"], prefixes, keys, message)
    for overrides, key in [
        (["world=maze", "++tuner.params.max_depth=2", "seed=1"], "tuner.params.max_depth"),
        (["tuner@foo=bar"], "tuner@foo"),
        (["~obstacles.rho"], "obstacles.rho"),
    ]:
        with pytest.raises(NavTunerError) as info:
            refuse_owned(overrides, prefixes, keys, message)
        assert str(info.value) == f"`x` sets {key} itself"
