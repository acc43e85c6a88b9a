"""Every option of every config group composes and validates; bad overrides are one-line errors."""

from __future__ import annotations

import pytest

from navtuner_cli.config import compose, conf_dir, episode_spec, to_object
from navtuner_cli.errors import NavTunerError
from navtuner_cli.spec import EpisodeSpec

GROUPS = sorted(p.name for p in conf_dir().iterdir() if p.is_dir() and p.name != "hydra")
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
