"""`navtuner collect` from the command line: summary, resume, refused inputs (exit 2)."""

from __future__ import annotations

import json
import sys
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "learn"))

from cli_run import run_cli as _run  # noqa: E402


@pytest.fixture
def base(tmp_path):
    return [
        f"paths.runs_dir={tmp_path / 'runs'}",
        "collect.name=cli",
        "collect.rhos=[0.75,1.5]",
        "collect.runs=2",
        "collect.bins.max_depth=[1.5,3.0,4.5]",
        "collect.bins.planner_frequency=[0.25,1.0]",
        "collect.episode_fn=test_collect:crafted_episode",
        "executor.n_jobs=1",
    ]


def test_collect_prints_summary_writes_outputs_and_resumes(base, tmp_path, capsys):
    code, out, err = _run(["collect", "-q", *base], capsys)
    assert code == 0, err
    lines = out.strip().splitlines()
    assert lines[0].startswith("max_depth: sweep cli: 12 episodes, 12 done, 0 skipped, 0 errors")
    assert lines[1].startswith("planner_frequency: sweep cli: 8 episodes, 8 done, 0 skipped")
    assert lines[2].startswith("dataset: 30 samples from 20 episodes")
    assert lines[3] == "best values at rho 0.75 m: d_LA 3, f_GP 1"
    assert lines[4] == "best values at rho 1.5 m: d_LA 4.5, f_GP 0.25"
    run = tmp_path / "runs" / "cli"
    assert {p.name for p in run.iterdir()} == {
        "max_depth",
        "planner_frequency",
        "dataset.npz",
        "best_values.json",
        "best_values.png",
    }
    meta = json.loads((run / "max_depth" / "meta.json").read_text())
    assert meta["command"].startswith("navtuner collect --quiet paths.runs_dir=")
    code, out, _ = _run(["collect", "-q", *base], capsys)
    assert code == 0 and "0 done, 12 skipped" in out and "0 done, 8 skipped" in out
    # Another N is another sweep: refused without --force, nothing changed.
    code, _, err = _run(["collect", "-q", *base, "collect.runs=3"], capsys)
    assert code == 2 and "use a new name or --force" in err and len(err.strip().splitlines()) == 1


@pytest.mark.parametrize(
    "extra, message",
    [
        (["collect.parameters=[max_depth,speed]"], "unknown parameter 'speed'"),
        (["tuner=oracle"], "sets tuner itself"),
        (["collect.bins.max_depth=[1.25]"], "is not one of its bins"),
        (["collect.runs=0"], "collect.runs must be an integer >= 1"),
        (["collect.episode_fn=nowhere:fn"], "cannot import nowhere"),
        (["executor=dask"], "executor=dask needs executor.address"),
    ],
)
def test_bad_input_one_line_exit_2_nothing_written(base, tmp_path, capsys, extra, message):
    code, out, err = _run(["collect", "-q", *base, *extra], capsys)
    assert code == 2
    assert message in err and len(err.strip().splitlines()) == 1 and "Traceback" not in err
    assert not (tmp_path / "runs").exists()


def test_a_sweep_folder_is_not_a_collection(base, tmp_path, capsys):
    (tmp_path / "runs" / "cli").mkdir(parents=True)
    (tmp_path / "runs" / "cli" / "ledger.sqlite").write_bytes(b"")
    code, _, err = _run(["collect", "-q", *base], capsys)
    assert code == 2 and "holds a sweep, not a collection" in err
    assert [p.name for p in (tmp_path / "runs" / "cli").iterdir()] == ["ledger.sqlite"]


def test_oracle_without_collect_output_exit_2(tmp_path, capsys, monkeypatch, nothing_shipped):
    monkeypatch.chdir(tmp_path)
    missing = tmp_path / "nothing" / "best_values.json"
    code, _, err = _run(["run", "tuner=oracle", f"tuner.best_values={missing}"], capsys)
    assert code == 2 and f"no best-values file at {missing}" in err
    assert len(err.strip().splitlines()) == 1
    code, _, err = _run(["run", "tuner=oracle"], capsys)
    assert code == 2 and "run `navtuner collect` first" in err
    assert not (tmp_path / "runs").exists()
