"""`navtuner world info` and `navtuner world render` through the CLI."""

import json
import os

import pytest
from typer.testing import CliRunner

from navtuner_cli.cli import app

runner = CliRunner()


def _run(*args):
    return runner.invoke(app, ["world", *args])


def test_info_json_is_the_whole_world_and_deterministic():
    a = _run("info", "obstacles.count=30", "obstacles.rho=1.25", "seed=3", "--json")
    b = _run("info", "obstacles.count=30", "obstacles.rho=1.25", "seed=3", "--json")
    c = _run("info", "obstacles.count=30", "obstacles.rho=1.25", "seed=4", "--json")
    assert a.exit_code == 0, a.output
    assert a.stdout == b.stdout and a.stdout != c.stdout
    d = json.loads(a.stdout)
    assert d["world"] == "maze" and d["seed"] == 3 and d["layout"] == 0
    assert d["requested"] == 30 and d["placed"] == len(d["obstacles"]) == 30
    assert len(d["holes"]) > 0 and d["rho"] == 1.25 and d["placement"] == "uniform"


def test_info_reports_the_five_difficulty_metrics():
    d = json.loads(_run("info", "obstacles.count=30", "seed=3", "--json").stdout)["difficulty"]
    assert set(d) == {"distance_closest_obstacle", "average_visibility", "dispersion",
                      "characteristic_dimension", "tortuosity"}  # fmt: skip
    assert 0.0 < d["distance_closest_obstacle"] < d["average_visibility"] <= 5.5
    assert d["tortuosity"] >= 1.0 and d["dispersion"] >= 0.0
    text = _run("info", "obstacles.count=30", "seed=3").stdout
    assert f"tortuosity {d['tortuosity']:.2f}" in text
    assert f"closest obstacle {d['distance_closest_obstacle']:.2f} m" in text


def test_info_text_reports_requested_and_placed():
    r = _run("info", "obstacles.count=200", "obstacles.rho=1.5", "seed=2")
    assert r.exit_code == 0, r.output
    assert "of 200 requested" in r.stdout and "placed" in r.stdout
    placed = json.loads(_run("info", "obstacles.count=200", "obstacles.rho=1.5", "seed=2",
                             "--json").stdout)["placed"]  # fmt: skip
    assert placed < 200 and f"{placed} placed of 200 requested" in r.stdout


@pytest.mark.parametrize("world", ["maze", "campus", "sector", "office"])
def test_render_every_world_writes_a_png(tmp_path, world):
    out = tmp_path / f"{world}.png"
    r = _run("render", f"world={world}", "obstacles.fraction=0.25",
             "obstacles.types=[box_030,cylinder_d010]", "--out", str(out), "--dpi", "40")  # fmt: skip
    assert r.exit_code == 0, r.output
    data = out.read_bytes()
    assert data[:8] == b"\x89PNG\r\n\x1a\n" and len(data) > 5000


@pytest.mark.parametrize(
    "overrides, match",
    [
        (["world=moon"], "moon"),
        (["world.name=moon"], "unknown world 'moon'"),
        (["obstacles.rho=0.6"], "obstacles.rho"),
        (["obstacles.count=-5"], "obstacles.count"),
        (["obstacles.fraction=1.2"], "obstacles.fraction"),
        (["obstacles.types=[barrel]"], "obstacles.types[0] must be one of"),
        (["obstacles.count=200", "obstacles.rho=1.5", "obstacles.strict=true"], "only"),
        (["obstacles.colour=red"], "colour"),
    ],
)
def test_bad_input_exits_2_with_one_line_and_no_file(tmp_path, overrides, match):
    out = tmp_path / "w.png"
    for args in (["render", *overrides, "--out", str(out)], ["info", *overrides]):
        r = _run(*args)
        assert r.exit_code == 2, r.output
        lines = r.stderr.strip().splitlines()
        assert len(lines) == 1 and lines[0].startswith("error: ") and match in lines[0]
        assert "Traceback" not in r.output
    assert not out.exists()


def test_unwritable_output_path_exits_2(tmp_path):
    missing = tmp_path / "no" / "such" / "dir" / "w.png"
    r = _run("render", "--out", str(missing))
    assert (
        r.exit_code == 2
        and "does not exist" in r.stderr
        and len(r.stderr.strip().splitlines()) == 1
    )
    assert not missing.exists()
    locked = tmp_path / "locked"
    locked.mkdir()
    os.chmod(locked, 0o500)
    try:
        if os.access(locked, os.W_OK):  # running as root: permissions are not enforced
            pytest.skip("permissions not enforced for this user")
        r = _run("render", "--out", str(locked / "w.png"))
        assert r.exit_code == 2 and "permission denied" in r.stderr
        assert not (locked / "w.png").exists()
    finally:
        os.chmod(locked, 0o700)


@pytest.mark.parametrize("command", ["render", "info"])
def test_ctrl_c_is_one_line_exit_130_and_writes_nothing(command, tmp_path, monkeypatch, capsys):
    from navtuner_cli.cli import main
    from navtuner_cli.commands import world as world_cmd

    def interrupted(*a, **kw):
        raise KeyboardInterrupt

    monkeypatch.setattr(world_cmd, "_build", interrupted)
    out = tmp_path / "w.png"
    args = ["world", command, "world=office"] + (["--out", str(out)] if command == "render" else [])
    with pytest.raises(SystemExit) as exc:
        main(args)
    assert exc.value.code == 130
    lines = capsys.readouterr().err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("interrupted: ")
    assert f"`navtuner world {command} world=office" in lines[0]
    assert not out.exists() and not list(tmp_path.iterdir())
