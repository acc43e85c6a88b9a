"""`navtuner train dqn` end to end: train, evaluate the model with `navtuner run`, refuse bad models."""

import json
import sys
from pathlib import Path

import pytest
from typer.testing import CliRunner

from navtuner_cli.cli import app

sys.path.insert(0, str(Path(__file__).resolve().parent))
from cli_run import run_cli  # noqa: E402


def _main(argv, capsys) -> tuple[int, str]:
    """Through `main`, which turns a NavTunerError into one line and exit 2."""
    code, out, err = run_cli(argv, capsys)
    return code, out + err

TINY = [
    "tuner.dqn.rollouts=2",
    "tuner.dqn.actors=2",
    "tuner.dqn.episode_timeout=6",
    "tuner.dqn.learning_starts=2",
    "tuner.dqn.batch_size=4",
    "tuner.hidden=[16]",
]


@pytest.fixture(scope="module")
def model(tmp_path_factory):
    runs = tmp_path_factory.mktemp("runs")
    res = CliRunner().invoke(
        app, ["train", "dqn", "--quiet", "tuner=dqn_2d_scratch", *TINY, f"paths.runs_dir={runs}"]
    )
    assert res.exit_code == 0, res.output
    assert "trained dqn_2d_scratch: 2 rollouts" in res.output
    return runs / "train_dqn_2d_scratch" / "models" / "dqn_2d_scratch" / "model.pt"


def test_train_then_run_with_the_model(model):
    res = CliRunner().invoke(
        app,
        ["run", "--json", "tuner=dqn_2d_scratch", f"tuner.model={model}", "episode.timeout=8", "seed=2"],
    )
    assert res.exit_code == 0, res.output
    out = json.loads(res.output.strip().splitlines()[-1])
    assert out["tuner"] == "dqn_2d_scratch"
    # The tuner acted at 2 s, 4 s and 6 s (the trace starts with the defaults at 0 s).
    assert [round(p["t"], 3) for p in out["param_trace"]][:4] == [0.0, 2.0, 4.0, 6.0][: len(out["param_trace"])]


@pytest.mark.parametrize("case", ["missing", "corrupt", "other_space"])
def test_bad_model_is_one_line_exit_2(model, tmp_path, capsys, case):
    if case == "missing":
        path = tmp_path / "nope.pt"
        override = "tuner=dqn_2d_scratch"
    elif case == "corrupt":
        path = tmp_path / "bad.pt"
        path.write_bytes(b"not a checkpoint")
        override = "tuner=dqn_2d_scratch"
    else:
        path = model
        override = "tuner=dqn_7d"
    code, output = _main(["run", override, f"tuner.model={path}", "episode.timeout=4"], capsys)
    assert code == 2
    lines = [ln for ln in output.splitlines() if ln.strip() and "pybullet build time" not in ln]
    assert len(lines) == 1 and lines[0].startswith("error:"), output
    if case == "other_space":
        assert "space" in lines[0]


def test_non_dqn_tuner_is_refused(tmp_path, capsys):
    code, output = _main(["train", "dqn", "tuner=fixed", f"paths.runs_dir={tmp_path}"], capsys)
    assert code == 2 and "needs a dqn tuner" in output
