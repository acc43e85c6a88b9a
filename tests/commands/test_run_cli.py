"""`navtuner run` through the CLI: JSON result, episode picture, bad input."""

import json

import pytest
from typer.testing import CliRunner

from navtuner_cli.cli import app

runner = CliRunner()
QUICK = ["seed=4"]  # empty maze, about 20 s of sim time


def test_json_result_has_the_documented_fields():
    r = runner.invoke(app, ["run", *QUICK, "--json"])
    assert r.exit_code == 0, r.output
    out = json.loads(r.stdout)
    for key in ("outcome", "path_length", "time", "l_min", "spl", "replans", "wall_time",
                "world", "seed", "tuner", "start", "goal"):  # fmt: skip
        assert key in out
    assert out["outcome"] == "success" and out["world"] == "maze" and out["seed"] == 4
    assert out["tuner"] == "fixed" and len(out["start"]) == 3 and len(out["goal"]) == 2


def test_plot_writes_a_png(tmp_path):
    png = tmp_path / "ep.png"
    r = runner.invoke(app, ["run", *QUICK, "--plot", str(png)])
    assert r.exit_code == 0, r.output
    assert "success" in r.stdout
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n" and png.stat().st_size > 20_000


@pytest.mark.parametrize(
    "args, words",
    [
        (["world=nope"], "choose one of: barn, campus, maze, office, sector"),
        (["planner.nope=1"], "nope"),
        (["obstacles.rho=0.8", "obstacles.fraction=0.5"], "obstacles.rho"),
        (["tuner=classifier_mlp", "tuner.model=/nonexistent/model.pt"], "model"),
        (["tuner.params.max_depth=9.0"], "max_depth"),
    ],
)
def test_bad_input_is_one_line_and_exit_2(args, words):
    r = runner.invoke(app, ["run", *args])
    assert r.exit_code == 2
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("error: ") and words in lines[0]
    assert "Traceback" not in r.output


def test_unwritable_plot_path_writes_nothing(tmp_path):
    target = tmp_path / "missing" / "ep.png"
    r = runner.invoke(app, ["run", *QUICK, "--plot", str(target)])
    assert r.exit_code == 2 and "does not exist" in r.stderr
    assert not target.parent.exists()


def test_sweep_refuses_a_bad_fixed_parameter_before_writing(tmp_path):
    r = runner.invoke(
        app, ["sweep", f"paths.runs_dir={tmp_path}", "sweep.name=bad", "tuner.params.max_depth=9"]
    )
    assert r.exit_code == 2 and "max_depth" in r.stderr
    assert not (tmp_path / "bad").exists()


def test_ctrl_c_in_the_episode_is_one_line_exit_130_and_writes_no_picture(
    tmp_path, monkeypatch, capsys
):
    from navtuner_cli.cli import main
    from navtuner_cli.experiment import episode

    def interrupted(*a, **kw):
        raise KeyboardInterrupt

    monkeypatch.setattr(episode, "simulate", interrupted)
    png = tmp_path / "ep.png"
    with pytest.raises(SystemExit) as exc:
        main(["run", *QUICK, "--plot", str(png)])
    assert exc.value.code == 130
    lines = capsys.readouterr().err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("interrupted: the episode was not finished")
    assert "navtuner run seed=4 --plot" in lines[0] and not png.exists()
