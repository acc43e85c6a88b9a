"""Every tuner preset composes through Hydra and builds through the registry."""

from pathlib import Path

import pytest
from tuner_helpers import context, observation, save_chooser, save_dqn, save_supervised, write_table

from navtuner_cli import params as P
from navtuner_cli.config import conf_dir, load_spec
from navtuner_cli.errors import NavTunerError
from navtuner_cli.params import Params
from navtuner_cli.policy import static_best
from navtuner_cli.spec import TunerSpec
from navtuner_cli.tuners import registry
from navtuner_cli.tuners.base import Tuner
from navtuner_cli.tuners.registry import make_tuner

PRESETS = sorted(p.stem for p in (conf_dir() / "tuner").glob("*.yaml"))

EXPECTED = {
    "fixed": ("fixed", None, None, None),
    "oracle": ("oracle", None, None, None),
    "static": ("static", None, None, None),
    "classifier_linear": ("classifier", "linear", "2d", None),
    "classifier_mlp": ("classifier", "mlp", "2d", None),
    "classifier_cnn": ("classifier", "cnn", "2d", None),
    "regressor_linear": ("regressor", "linear", "2d", None),
    "regressor_mlp": ("regressor", "mlp", "2d", None),
    "regressor_cnn": ("regressor", "cnn", "2d", None),
    "dqn_2d_scratch": ("dqn", "mlp", "2d", "scratch"),
    "dqn_2d_warm": ("dqn", "mlp", "2d", "warm"),
    "dqn_7d": ("dqn", "mlp", "7d", "scratch"),
    "dqn_2d_long": ("dqn", "mlp", "2d", "scratch"),
    "dqn_library": ("dqn", "mlp", "library", "warm"),
}


def test_the_paper_presets_exist():
    assert set(EXPECTED) <= set(PRESETS)
    assert {"classifier", "regressor", "dqn"} <= set(PRESETS)  # composable bases


@pytest.mark.parametrize("name", sorted(EXPECTED))
def test_preset_composes(name):
    spec = load_spec([f"tuner={name}"]).tuner
    kind, arch, space, init = EXPECTED[name]
    assert spec.name == name and spec.kind == kind
    for field, want in (("arch", arch), ("space", space), ("init", init)):
        if want is not None:
            assert getattr(spec, field) == want


def test_preset_fields_inherit_from_the_base_and_override():
    warm = load_spec(["tuner=dqn_2d_warm"]).tuner
    assert (warm.dqn.buffer_size, warm.dqn.batch_size, warm.dqn.target_sync) == (50000, 128, 100)
    assert warm.dqn.gamma == 0.99 and warm.dqn.warm_rollouts == 200
    assert load_spec(["tuner=dqn_7d"]).tuner.dqn.rollouts == 4000
    # A combination the paper did not run: a warm-started 7D tuner with a cnn trunk.
    combo = load_spec(["tuner=dqn", "tuner.space=7d", "tuner.init=warm", "tuner.arch=cnn"]).tuner
    assert (combo.kind, combo.space, combo.init, combo.arch) == ("dqn", "7d", "warm", "cnn")
    reg = load_spec(["tuner=regressor_cnn", "tuner.supervised.lr=0.05"]).tuner
    assert reg.kind == "regressor" and reg.supervised.lr == 0.05 and reg.supervised.epochs == 60


def _artefacts(spec: TunerSpec, runs: Path) -> None:
    """What each kind reads, at the place lookup expects it."""
    target = runs / "train" / "models" / spec.name / "model.pt"
    if spec.kind in ("classifier", "regressor"):
        save_supervised(target, task=spec.kind, arch=spec.arch, space=spec.space)
    elif spec.kind == "dqn":
        save_dqn(target, arch=spec.arch, space=spec.space)
    elif spec.kind == "chooser":
        save_chooser(target, arch=spec.arch)
    elif spec.kind == "oracle":
        write_table(runs / "collect" / "best_values.json")
    elif spec.kind == "static":
        entry = {"world": "maze", "placement": "uniform", "rho": 1.0, "per": "world",
                 "fractions": [0.0], "params": {"max_depth": 1.5}, "objective": {}, "seeds": [0]}
        (runs / "static").mkdir(parents=True)
        static_best.write(runs / "static" / static_best.FILENAME,
                         {"format": static_best.FORMAT, "entries": [entry]})  # fmt: skip


@pytest.mark.parametrize("name", PRESETS)
def test_registry_builds_every_preset(tmp_path, name):
    full = load_spec([f"tuner={name}"])
    runs = tmp_path / "runs"
    _artefacts(full.tuner, runs)
    tuner = make_tuner(full.tuner, runs_dir=runs)
    assert isinstance(tuner, Tuner) and tuner.name == name
    start = tuner.reset(context(full))
    assert isinstance(start, Params)
    out = tuner.act(observation(params=start))
    P.validate(out)
    # Learned tuners only move the parameters of their space (a DQN over library
    # members applies whole members).
    if full.tuner.kind in ("classifier", "regressor", "dqn") and full.tuner.space != "library":
        names = P.space(full.tuner.space)
        for n in set(P.NAMES) - set(names):
            assert getattr(out, n) == getattr(start, n)


def test_unknown_choices_are_one_line_errors():
    with pytest.raises(NavTunerError, match="unknown tuner kind 'ppo'") as err:
        make_tuner(TunerSpec(kind="ppo"))
    assert "\n" not in str(err.value)
    with pytest.raises(NavTunerError, match="tuner.arch"):
        make_tuner(TunerSpec(kind="classifier", arch="rnn"))
    with pytest.raises(NavTunerError, match="parameter space"):
        make_tuner(TunerSpec(kind="dqn", space="3d"))
    with pytest.raises(NavTunerError, match="tuner.observation"):
        make_tuner(TunerSpec(kind="dqn", observation="camera"))


def test_registry_refuses_duplicate_kinds():
    with pytest.raises(ValueError, match="already registered"):
        registry.register("dqn", lambda spec, runs: None)
    assert registry.kinds() == [
        "chooser", "classifier", "dqn", "fixed", "oracle", "regressor", "static"
    ]


def test_model_backed_tuner_without_a_model(tmp_path, nothing_shipped):
    spec = load_spec(["tuner=classifier_mlp"]).tuner
    with pytest.raises(NavTunerError, match="no trained model for tuner 'classifier_mlp'"):
        make_tuner(spec, runs_dir=tmp_path)
