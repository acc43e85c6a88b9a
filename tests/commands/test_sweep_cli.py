"""`navtuner sweep` from the command line: summary, exit codes, multirun via joblib."""

from __future__ import annotations

import json
import shlex
import subprocess
import sys
from pathlib import Path

import pytest

from navtuner_cli.errors import EXIT_EPISODE_ERRORS

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "experiment"))

from cli_run import run_cli as _run  # noqa: E402
from sweep_helpers import cli_cmd, ledger_rows, worker_env  # noqa: E402

from navtuner_cli.commands import recorded_command  # noqa: E402


@pytest.fixture
def base(tmp_path):
    return [
        f"paths.runs_dir={tmp_path / 'runs'}",
        "sweep.episode_fn=sweep_episodes:quick",
        "executor.n_jobs=1",
        "sweep.name=cli",
    ]


def test_sweep_prints_summary_and_resumes(base, tmp_path, capsys):
    grid = "sweep.axes={robot: [kinematic, dynamic], obstacles.fraction: [0, 0.5, 1.0]}"
    code, out, _ = _run(["sweep", "--quiet", *base, grid, "sweep.seeds=3"], capsys)
    assert code == 0
    assert "sweep cli: 18 episodes, 18 done, 0 skipped, 0 errors; SR" in out
    assert len(ledger_rows(tmp_path / "runs" / "cli")) == 18
    code, out, _ = _run(["sweep", "--quiet", *base, grid, "sweep.seeds=3"], capsys)
    assert code == 0 and "0 done, 18 skipped" in out
    code, _, err = _run(["sweep", "--quiet", *base, grid, "sweep.seeds=4"], capsys)
    assert code == 2 and "use a new name or --force" in err
    code, out, _ = _run(["sweep", "--quiet", "--force", *base, grid, "sweep.seeds=4"], capsys)
    assert code == 0 and "24 done, 0 skipped" in out


def test_meta_records_the_command_with_its_options_first_and_spelled_long(base, tmp_path, capsys):
    grid = "sweep.axes={robot: [kinematic]}"
    code, _, err = _run(["sweep", *base, grid, "sweep.seeds=1", "-q"], capsys)
    assert code == 0, err
    meta = json.loads((tmp_path / "runs" / "cli" / "meta.json").read_text())
    assert meta["command"] == shlex.join(["navtuner", "sweep", "--quiet", *base, grid, "sweep.seeds=1"])


def test_recorded_command_keeps_strings_and_switches_that_are_on():
    flags = ["--scale=quick", ("--force", False), "--out=my runs", ("--quiet", True)]
    assert recorded_command("reproduce", flags, ["a=1", "b=[x, y]"]) == (
        "navtuner reproduce --scale=quick '--out=my runs' --quiet a=1 'b=[x, y]'"
    )
    assert recorded_command("tune-static") == "navtuner tune-static"


def test_error_episodes_reported_and_retried(base, capsys):
    ov = [*base, "sweep.episode_fn=sweep_episodes:failing", "sweep.seeds=8"]
    code, out, err = _run(["sweep", "-q", *ov], capsys)
    # Finished, with holes: exit 3, so `navtuner sweep ... && navtuner report ...` stops.
    assert code == EXIT_EPISODE_ERRORS == 3
    assert "6 done, 0 skipped, 2 errors" in out and "2 episodes raised" in err
    code, out, err = _run(["sweep", "-q", *ov], capsys)
    assert "0 done, 8 skipped, 0 errors" in out
    assert code == 3 and "2 episodes are recorded as errors" in err and "--retry-errors" in err
    code, out, _ = _run(["sweep", "-q", "--retry-errors", *ov], capsys)
    assert code == 3 and "0 done, 6 skipped, 2 errors" in out
    clean = [*base, "sweep.name=clean", "sweep.episode_fn=sweep_episodes:quick", "sweep.seeds=8"]
    code, out, err = _run(["sweep", "-q", *clean], capsys)
    assert code == 0 and err == ""


@pytest.mark.parametrize(
    "extra",
    [
        ["obstacles.fractoin=0.5"],
        ["world=atlantis"],
        ["episode.timeout=soon"],
        ["sweep.axes={robot: []}"],
        ["sweep.seeds=0"],
        ["sweep.name=../../etc"],
        ["sweep.name=a b"],
        ["executor=dask"],
        ["robot=kinematic,dynamic"],  # a sweep value without -m
    ],
)
def test_bad_input_exit_2_one_line_nothing_written(base, tmp_path, capsys, extra):
    code, out, err = _run(["sweep", "-q", *base, *extra], capsys)
    assert code == 2
    assert err.startswith("error: ") and err.count("\n") == 1 and "Traceback" not in err
    assert not (tmp_path / "runs").exists()


def test_unwritable_runs_dir(base, tmp_path, capsys):
    (tmp_path / "afile").write_text("")
    code, _, err = _run(["sweep", "-q", *base, f"paths.runs_dir={tmp_path / 'afile' / 'r'}"], capsys)
    assert code == 2 and "not writable" in err and err.count("\n") == 1


def test_unreachable_dask_in_a_real_process(base, tmp_path):
    proc = subprocess.run(
        cli_cmd(
            "sweep", *base, "executor=dask", "executor.address=tcp://127.0.0.1:9",
            "executor.connect_timeout=1",
        ),
        env=worker_env(),
        capture_output=True,
        text=True,
        timeout=60,
    )
    assert proc.returncode == 2
    lines = [ln for ln in proc.stderr.splitlines() if ln.strip()]
    assert lines == [lines[0]] and lines[0].startswith("error: cannot reach the dask scheduler")
    assert not (tmp_path / "runs").exists()


def test_multirun_joblib_launcher(base, tmp_path):
    runs = tmp_path / "runs"
    args = [
        "sweep", "-m", "-q", "hydra/launcher=joblib", "hydra.launcher.n_jobs=2",
        *base, "sweep.name=mr", "robot=kinematic,dynamic", "obstacles.fraction=0,0.5",
        "sweep.seeds=3",
    ]
    proc = subprocess.run(cli_cmd(*args), env=worker_env(), capture_output=True, text=True,
                          timeout=120, cwd=tmp_path)
    assert proc.returncode == 0, proc.stderr
    jobs = sorted(p.parent.name for p in (runs / "mr").glob("*/ledger.sqlite"))
    assert jobs == [
        "obstacles.fraction=0,robot=dynamic",
        "obstacles.fraction=0,robot=kinematic",
        "obstacles.fraction=0.5,robot=dynamic",
        "obstacles.fraction=0.5,robot=kinematic",
    ]
    for job in jobs:
        assert len(ledger_rows(runs / "mr" / job)) == 3
        assert (runs / "mr" / job / "config.yaml").is_file()
    # Each record carries its job's swept values, so the jobs read back as one result set.
    from navtuner_cli.experiment.ledger import Ledger

    with Ledger(runs / "mr" / "obstacles.fraction=0.5,robot=dynamic", create=False) as led:
        rec = next(led.records())
        assert rec["axes"] == {"robot": "dynamic", "obstacles.fraction": 0.5, "seed": rec["spec"]["seed"]}
        assert rec["spec"]["robot"]["mode"] == "dynamic"
    assert proc.stdout.count("3 done, 0 skipped") == 4
    # Hydra's own outputs stay under the sweep, not in the working directory.
    assert sorted(p.name for p in tmp_path.iterdir()) == ["runs"]
    assert (runs / "mr" / ".hydra" / "multirun.yaml").is_file()

    again = subprocess.run(cli_cmd(*args), env=worker_env(), capture_output=True, text=True,
                           timeout=120, cwd=tmp_path)
    assert again.returncode == 0 and again.stdout.count("0 done, 3 skipped") == 4


def test_multirun_bad_combination_writes_nothing(base, tmp_path, capsys):
    code, _, err = _run(["sweep", "-m", "-q", *base, "robot=kinematic,nosuch"], capsys)
    assert code == 2 and "robot/nosuch" in err and err.count("\n") == 1
    assert not (tmp_path / "runs").exists()


@pytest.mark.parametrize(
    ("extra", "message"),
    [
        (["obstacles.fraction=-0.5"], "obstacles.fraction must be in [0, 1], got -0.5"),
        (["sweep.axes={obstacles.fraction: [0, 0.5, -0.5]}"], "got -0.5"),
        (["sweep.axes={episode.timeout: [100.0, 0.0]}"], "episode.timeout must be > 0"),
        (["sweep.axes={tuner.params.feasibility_check_no_poses: [5, 2.5]}"], "got 2.5"),
    ],
)
def test_every_episode_spec_is_checked_before_anything_is_written(base, tmp_path, capsys, extra, message):
    """One bad cell of the grid refuses the whole sweep at planning time."""
    code, out, err = _run(["sweep", "-q", *base, *extra, "sweep.seeds=2"], capsys)
    assert code == 2 and message in err and len(err.strip().splitlines()) == 1
    assert "Traceback" not in err and out == ""
    assert not (tmp_path / "runs").exists()
