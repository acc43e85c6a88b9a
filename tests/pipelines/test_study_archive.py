"""A study's archive (`reproduce --archive`): ledgers kept as episode tables that the
report reads like ledgers, and a fresh study folder filled from the archive going on
with the archived study's id, running again a collection whose samples are gone."""

from __future__ import annotations

import json

import pandas as pd
import pytest

from analysis import loading
from navtuner_cli.errors import NavTunerError
from navtuner_cli.experiment.ledger import Ledger
from navtuner_cli.pipelines import study as R
from navtuner_cli.pipelines.study import archive
from navtuner_cli.pipelines.study import runner as study_run


def _spec(seed: int, tuner: str) -> dict:
    return {
        "seed": seed,
        "world": {"name": "maze", "layout": 0, "max_obstacles": 40},
        "obstacles": {"placement": "nonuniform", "rho": 0.75, "fraction": 0.5},
        "tuner": {"name": tuner, "kind": "fixed", "params": {"max_depth": 4.5}},
        "planner": {},
    }


def _ledger(folder):
    folder.mkdir(parents=True, exist_ok=True)
    with Ledger(folder) as ledger:
        for i, (tuner, outcome) in enumerate([("fixed", "success"), ("dqn_7d", "timeout"), ("fixed", "collision")]):
            result = {"outcome": outcome, "path_length": 10.0 + i, "time": 30.0, "spl": 0.5 * (i == 0),
                      "param_trace": [{"t": 0.0, "max_depth": 4.5}], "difficulty": {"dispersion": 3.0}}
            ledger.record(f"k{i}", {"tuner": tuner, "obstacles.fraction": 0.5}, _spec(300000 + i, tuner), result)
        ledger.record("k9", {"tuner": "fixed"}, _spec(9, "fixed"), error="Traceback ...\nValueError: x")


def test_an_episode_table_reads_back_as_its_ledger(tmp_path):
    run = tmp_path / "a" / "eval_maze"
    _ledger(run)
    before = loading.load(tmp_path / "a")
    table = loading.write_table(run)
    kept = tmp_path / "b" / "eval_maze"
    kept.mkdir(parents=True)
    table.rename(kept / table.name)
    after = loading.load(tmp_path / "b")
    assert list(after.columns) == list(before.columns)
    pd.testing.assert_frame_equal(
        after.drop(columns="run"), before.drop(columns="run"), check_dtype=False
    )
    assert (after["run"] == "b/eval_maze").all() and (before["run"] == "a/eval_maze").all()
    assert "param_trace" not in after and after.loc[after.key == "k9", "outcome"].item() == "error"


def test_a_folder_with_both_reads_its_ledger_and_a_damaged_table_is_one_line(tmp_path):
    run = tmp_path / "r"
    _ledger(run)
    loading.write_table(run)
    assert loading.find_ledgers(run) == [run / "ledger.sqlite"]
    bad = tmp_path / "bad"
    bad.mkdir()
    (bad / "episodes.csv.gz").write_bytes(b"not gzip")
    with pytest.raises(NavTunerError, match="unreadable episodes table"):
        loading.load(bad)


def _stand_ins(monkeypatch, calls):
    def make(stage):
        def runner(study, unit, quiet, command, note=None):
            calls.append(unit.name)
            if stage == "collect":
                col = study.out / unit.info["name"]
                _ledger(col / "max_depth")
                (col / "best_values.json").parent.mkdir(parents=True, exist_ok=True)
                (col / "best_values.json").write_text("{}")
                (col / "dataset.npz").write_bytes(b"samples")
            if stage == "supervised":
                import torch

                from navtuner_cli.policy import checkpoint

                path = study.out / unit.info["collect"] / "models" / unit.info["preset"] / "model.pt"
                path.parent.mkdir(parents=True, exist_ok=True)
                meta = {"kind": "classifier", "study": study.id, "optimiser_note": "dropped"}
                checkpoint.save(path, {"net": {"w": torch.ones(2)}, "optimizer": {"lr": 1.0}}, meta)
            return f"ran {unit.name}", [study_run._measure(f"{stage}:x", 1, 1.0, 1)]

        return runner

    monkeypatch.setattr(study_run, "_RUNNERS", {s: make(s) for s in R.STAGES})


def test_a_fresh_folder_goes_on_from_the_archive_with_the_archived_id(tmp_path, monkeypatch):
    calls: list[str] = []
    _stand_ins(monkeypatch, calls)
    kept = tmp_path / "kept"
    study = R.plan("smoke", tmp_path / "s")
    R.run(R.select(study, ["collect"]), say=lambda s: None, archive=kept)
    state = json.loads((kept / R.STATE_FILE).read_text())
    assert set(state["units"]) == {"collect"} and state["units"]["collect"]["commit"] is not None
    assert (kept / "collect_smoke" / "best_values.json").is_file()
    assert (kept / "collect_smoke" / "max_depth" / "episodes.csv.gz").is_file()
    assert not (kept / "collect_smoke" / "dataset.npz").exists()  # samples stay behind
    assert not (kept / "collect_smoke" / "max_depth" / "ledger.sqlite").exists()

    # A fresh checkout: a new folder, planned with a new id, filled from the archive.
    fresh = R.plan("smoke", tmp_path / "fresh")
    assert fresh.id != state["id"]
    calls.clear()
    said: list[str] = []
    R.run(R.select(fresh, ["collect", "supervised/classifier_linear"]), say=said.append, archive=kept)
    assert any("restored from the archive" in s for s in said)
    # The samples are gone and a supervised training still needs them: collect runs again.
    assert calls == ["collect", "supervised/classifier_linear"]
    assert any("what a later unit reads from it is gone" in s for s in said)
    after = json.loads((fresh.out / R.STATE_FILE).read_text())
    assert after["id"] == state["id"]  # the archived id, not the one planned
    assert set(json.loads((kept / R.STATE_FILE).read_text())["units"]) == {
        "collect", "supervised/classifier_linear"}  # fmt: skip
    from navtuner_cli.policy import checkpoint

    weights, meta = checkpoint.load(kept / "collect_smoke" / "models" / "classifier_linear" / "model.pt")
    assert set(weights) == {"net"} and meta["study"] == state["id"]  # weights only, the study's id kept
    assert "optimiser_note" not in meta


def test_units_done_before_the_archive_was_named_are_archived(tmp_path, monkeypatch):
    calls: list[str] = []
    _stand_ins(monkeypatch, calls)
    study = R.plan("smoke", tmp_path / "s")
    R.run(R.select(study, ["collect"]), say=lambda s: None)
    kept = tmp_path / "kept"
    R.run(R.select(study, ["collect"]), say=lambda s: None, archive=kept)
    assert calls == ["collect"]  # not run again, but archived
    assert set(json.loads((kept / R.STATE_FILE).read_text())["units"]) == {"collect"}
    assert archive.restore(tmp_path / "other", tmp_path / "nothing") == 0
