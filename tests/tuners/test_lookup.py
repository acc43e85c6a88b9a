"""Finding models and best values under the runs folder."""

import os

import pytest

from navtuner_cli.errors import NavTunerError
from navtuner_cli.spec import TunerSpec
from navtuner_cli.tuners.lookup import best_values_path, find_latest, model_path, resolve

pytestmark = pytest.mark.usefixtures("nothing_shipped")  # lookups in the runs folder only


def touch(path, mtime):
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text("x")
    os.utime(path, (mtime, mtime))
    return path


def test_find_latest_by_mtime(tmp_path):
    assert find_latest(tmp_path / "absent", "best_values.json") is None
    assert find_latest(tmp_path, "best_values.json") is None
    touch(tmp_path / "a" / "best_values.json", 2_000_000)
    newest = touch(tmp_path / "b" / "c" / "best_values.json", 3_000_000)
    touch(tmp_path / "d" / "best_values.json", 1_000_000)
    assert find_latest(tmp_path, "best_values.json") == newest


def test_model_lookup_by_tuner_name(tmp_path):
    touch(tmp_path / "t1" / "models" / "dqn_7d" / "model.pt", 3_000_000)
    mine = touch(tmp_path / "t2" / "models" / "dqn_2d_warm" / "model.pt", 2_000_000)
    touch(tmp_path / "t3" / "models" / "dqn_2d_warm" / "model.pt", 1_000_000)
    spec = TunerSpec(name="dqn_2d_warm", kind="dqn")
    assert model_path(spec, tmp_path) == mine
    explicit = TunerSpec(name="dqn_2d_warm", kind="dqn", model=str(tmp_path / "x.pt"))
    assert model_path(explicit, tmp_path) == tmp_path / "x.pt"
    with pytest.raises(NavTunerError, match="no trained model for tuner 'classifier_cnn'"):
        model_path(TunerSpec(name="classifier_cnn", kind="classifier"), tmp_path)


def test_resolve_fills_paths(tmp_path):
    bv = touch(tmp_path / "c" / "best_values.json", 1_000_000)
    spec = resolve(TunerSpec(name="oracle", kind="oracle"), tmp_path)
    assert spec.best_values == str(bv.resolve())
    assert resolve(TunerSpec(), tmp_path) == TunerSpec()  # fixed reads no file
    with pytest.raises(NavTunerError):
        best_values_path(TunerSpec(kind="oracle"), tmp_path / "empty")
