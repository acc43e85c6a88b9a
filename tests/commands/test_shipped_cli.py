"""Shipped tuner files through the CLI: a fresh runs folder runs a learned tuner,
every command names the file it used on stderr, a damaged file is one line."""

import json
import sys
from pathlib import Path

import pytest
from typer.testing import CliRunner

from navtuner_cli.cli import app

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tuners"))
from tuner_helpers import empty_shipped_folder, save_dqn  # noqa: E402

runner = CliRunner()
QUICK = ["seed=4", "episode.timeout=4"]
PROVENANCE = ["--trained-by", "navtuner reproduce --scale paper", "--commit", "cd" * 20]


@pytest.fixture
def folder(tmp_path, monkeypatch):
    return empty_shipped_folder(tmp_path, monkeypatch)


def ship_dqn_7d(tmp_path, *extra):
    run = tmp_path / "train"
    save_dqn(run / "models" / "dqn_7d" / "model.pt", space="7d")
    r = runner.invoke(app, ["ship", str(run), "--preset", "dqn_7d", *PROVENANCE, "--seed", "7",
                            "--held-out", "sr=0.5", "--held-out", "note=smoke", *extra])  # fmt: skip
    assert r.exit_code == 0, r.output
    return r


def test_ship_then_run_in_an_empty_runs_folder(folder, tmp_path):
    r = ship_dqn_7d(tmp_path)
    assert "shipped " in r.stdout and "sha256" in r.stdout
    (entry,) = json.loads((folder / "manifest.json").read_text())["files"]
    assert entry["preset"] == "dqn_7d" and entry["kind"] == "dqn" and entry["seeds"] == [7]
    assert entry["held_out"] == {"sr": 0.5, "note": "smoke"}
    assert entry["trained_by"] == "navtuner reproduce --scale paper"
    r = runner.invoke(app, ["run", "tuner=dqn_7d", f"paths.runs_dir={tmp_path / 'runs'}",
                            *QUICK, "--json"])  # fmt: skip
    assert r.exit_code == 0, r.output
    assert json.loads(r.stdout)["tuner"] == "dqn_7d"  # stdout stays one JSON object
    assert r.stderr.strip().splitlines() == [
        f"tuner dqn_7d: model {folder / 'models/dqn_7d/model.pt'} "
        f"(shipped, trained by navtuner reproduce --scale paper at {'cd' * 6})"
    ]
    r = runner.invoke(app, ["ship", "--check"])
    assert r.exit_code == 0 and "1 shipped files, all match" in r.stdout


def test_a_sweep_names_each_tuners_file_once(folder, tmp_path):
    ship_dqn_7d(tmp_path)
    runs = tmp_path / "runs"
    mine = runs / "train_dqn_7d" / "models" / "dqn_7d" / "model.pt"
    save_dqn(mine, space="7d", seed=1)
    r = runner.invoke(app, ["sweep", f"paths.runs_dir={runs}", "sweep.name=s", "sweep.seeds=2",
                            "sweep.axes={tuner: [fixed, dqn_7d]}", *QUICK])  # fmt: skip
    assert r.exit_code == 0, r.output
    lines = [ln for ln in r.stderr.splitlines() if ln.startswith("tuner ")]
    assert lines == [f"tuner dqn_7d: model {mine} (runs folder)"]  # the runs folder wins
    r = runner.invoke(app, ["sweep", f"paths.runs_dir={runs}", "sweep.name=s", "sweep.seeds=2",
                            "sweep.axes={tuner: [fixed, dqn_7d]}", *QUICK, "-q"])  # fmt: skip
    assert r.exit_code == 0 and "tuner dqn_7d" not in r.stderr  # --quiet: the summary only


def test_a_changed_shipped_file_is_one_line_and_exit_2(folder, tmp_path):
    ship_dqn_7d(tmp_path)
    path = folder / "models" / "dqn_7d" / "model.pt"
    path.write_bytes(path.read_bytes() + b"\0")
    for args in (["run", "tuner=dqn_7d", f"paths.runs_dir={tmp_path / 'runs'}", *QUICK],
                 ["ship", "--check"]):  # fmt: skip
        r = runner.invoke(app, args)
        lines = r.stderr.strip().splitlines()
        assert r.exit_code == 2 and len(lines) == 1, r.output
        assert lines[0].startswith("error: shipped file") and "does not match its manifest" in lines[0]


def test_ship_refuses_what_it_cannot_place(folder, tmp_path):
    save_dqn(tmp_path / "train" / "models" / "dqn_7d" / "model.pt", space="7d")
    cases = [
        (["ship", str(tmp_path / "train"), "--preset", "fixed", *PROVENANCE], "reads no file"),
        (["ship", str(tmp_path / "train"), "--preset", "dqn_2d_warm", *PROVENANCE],
         "no trained model for tuner 'dqn_2d_warm'"),
        (["ship", str(tmp_path / "train" / "models" / "dqn_7d" / "model.pt"), "--preset",
          "dqn_2d_warm", *PROVENANCE], "this tuner needs space='2d'"),
        (["ship", str(tmp_path / "train"), "--preset", "dqn_7d", "--commit", "x", "--seed", "1"],
         "not in a study folder: say what trained it"),
    ]  # fmt: skip
    for args, words in cases:
        r = runner.invoke(app, args)
        lines = r.stderr.strip().splitlines()
        assert r.exit_code == 2 and len(lines) == 1 and words in lines[0], (args, r.output)
    assert json.loads((folder / "manifest.json").read_text())["files"] == []


def test_shipped_files_are_off_when_configured(folder, tmp_path):
    ship_dqn_7d(tmp_path)
    r = runner.invoke(app, ["run", "tuner=dqn_7d", f"paths.runs_dir={tmp_path / 'runs'}",
                            "paths.shipped=false", *QUICK])  # fmt: skip
    assert r.exit_code == 2 and "shipped models are off here" in r.stderr


def _record_seed(path, seed):
    from navtuner_cli.policy import checkpoint

    state, meta = checkpoint.load(path)
    checkpoint.save(path, state, {**meta, "seed": seed})


def test_best_of_ships_the_training_the_rule_picks_under_the_presets_name(folder, tmp_path):
    study = tmp_path / "study"
    for preset, seed, sr in (("dqn_7d", 0, 0.56), ("dqn_7d_s1", 1, 0.62), ("dqn_7d_s2", 2, 0.60)):
        d = study / f"train_{preset}" / "models" / preset
        save_dqn(d / "model.pt", space="7d", seed=seed)
        _record_seed(d / "model.pt", seed)  # as a real training does
        (d / "eval_log.csv").write_text(
            "rollout,episodes,successes,sr,sr_lo,sr_hi,spl\n"
            f"0,50,20,0.4,0,1,0.3\n4000,50,{round(sr * 50)},{sr},0,1,0.5\n"
        )
    r = runner.invoke(app, ["ship", str(study), "--preset", "dqn_7d", "--best-of", "dqn_7d_s1",
                            "--best-of", "dqn_7d_s2", *PROVENANCE])  # fmt: skip
    assert r.exit_code == 0, r.output
    assert str(study / "train_dqn_7d_s1") in r.stdout  # the source: seed 1's training
    (entry,) = json.loads((folder / "manifest.json").read_text())["files"]
    assert entry["preset"] == "dqn_7d" and entry["path"] == "models/dqn_7d/model.pt"
    assert entry["seeds"] == [1]
    assert "training dqn_7d_s1, chosen among dqn_7d, dqn_7d_s1, dqn_7d_s2" in entry["trained_by"]
    assert entry["held_out"]["greedy_sr_final"] == {"dqn_7d": 0.56, "dqn_7d_s1": 0.62, "dqn_7d_s2": 0.6}
    r = runner.invoke(app, ["ship", str(study), "--preset", "oracle", "--best-of", "x", *PROVENANCE])
    assert r.exit_code == 2 and "--best-of picks among DQN trainings" in r.output


def test_shipping_from_a_study_folder_records_its_scale_and_the_units_commit(folder, tmp_path):
    study = tmp_path / "study"
    for preset in ("dqn_7d", "dqn_7d_s2"):
        save_dqn(study / f"train_{preset}" / "models" / preset / "model.pt", space="7d")
    units = {"dqn/dqn_7d": {"commit": "ef" * 20}, "dqn/dqn_7d_s2": {"commit": "e2" * 20}}
    (study / "reproduce.json").write_text(json.dumps({"scale": "paper", "units": units}))
    for preset in ("dqn_7d", "dqn_7d_s2"):
        r = runner.invoke(app, ["ship", str(study / f"train_{preset}"), "--preset", preset])
        assert r.exit_code == 0, r.output
    entries = {e["preset"]: e for e in json.loads((folder / "manifest.json").read_text())["files"]}
    # the model records no seed: its preset's training seed (dqn_7d the episode seed 0)
    assert entries["dqn_7d"]["commit"] == "ef" * 20 and entries["dqn_7d"]["seeds"] == [0]
    assert entries["dqn_7d_s2"]["commit"] == "e2" * 20 and entries["dqn_7d_s2"]["seeds"] == [2]
    assert entries["dqn_7d"]["trained_by"] == "navtuner reproduce --scale paper"
    r = runner.invoke(app, ["ship", str(study / "train_dqn_7d"), "--preset", "oracle"])
    assert r.exit_code == 2
