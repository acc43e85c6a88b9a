"""The report's static-search section: history figure, best settings and the paired
held-out tables, from a search and two evaluation sweeps on stand-in episodes."""

from __future__ import annotations

import sys
from pathlib import Path

import pandas as pd
import pytest

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "learn"))

from static_episodes import landscape  # noqa: E402, F401 (puts the stand-ins on the path)

from analysis import report  # noqa: E402
from navtuner_cli.experiment.ledger import Ledger  # noqa: E402
from navtuner_cli.experiment.sweep import run_sweep  # noqa: E402
from navtuner_cli.pipelines.static_search import run_static  # noqa: E402


def test_report_draws_the_search_and_pairs_static_with_dv(tmp_path):
    runs = tmp_path / "runs"
    common = [f"paths.runs_dir={runs}", "executor.n_jobs=1"]
    run_static(
        [*common, "static.episode_fn=static_episodes:landscape", "static.trials=3",
         "static.batch=3", "static.seeds=4"],
        quiet=True,
    )  # fmt: skip
    held_out = [*common, "sweep.episode_fn=static_episodes:landscape", "sweep.seeds=12",
                "sweep.seed_start=100000", "obstacles.fraction=1.0"]  # fmt: skip
    run_sweep([*held_out, "sweep.name=dv", "tuner=fixed"], quiet=True)
    run_sweep([*held_out, "sweep.name=st", "tuner=static"], quiet=True)
    # A fixed tuner off the defaults on the same seeds: a parameter sweep, not DV.
    run_sweep([*held_out, "sweep.name=off", "tuner=fixed", "tuner.params.max_depth=1.5"], quiet=True)
    dirs = [runs / "static", runs / "off", runs / "dv", runs / "st"]
    rep = report.build(dirs, out=tmp_path / "report")
    names = {p.name for p in rep.files}
    want = {"static_search.png", "static_best.csv", "static_paired_vs_fixed.csv",
            "static_paired_vs_static.csv"}  # fmt: skip
    assert want <= names
    pairs = pd.read_csv(tmp_path / "report" / "static_paired_vs_fixed.csv")
    (row,) = pairs.to_dict("records")
    assert row["tuner"] == "static" and row["pairs"] == 12
    assert row["condition"] == "maze, uniform rho 1, 100 %"
    # b and c by hand from the two ledgers.
    ok = {}
    for name in ("dv", "st"):
        with Ledger(runs / name, create=False) as led:
            ok[name] = {
                r["spec"]["seed"]: r["result"]["outcome"] == "success" for r in led.records()
            }
    b = sum(ok["dv"][s] and not ok["st"][s] for s in ok["dv"])
    c = sum(ok["st"][s] and not ok["dv"][s] for s in ok["dv"])
    assert (row["only baseline"], row["only tuner"]) == (b, c)
    assert row["diff (points)"] == pytest.approx(100 * (c - b) / 12)
    # The same pairs seen from the static setting: DV against it, b and c swapped.
    vs = pd.read_csv(tmp_path / "report" / "static_paired_vs_static.csv")
    (dv_row,) = vs.to_dict("records")
    assert dv_row["tuner"] == "fixed" and dv_row["pairs"] == 12
    assert (dv_row["only baseline"], dv_row["only tuner"]) == (c, b)
    assert "static" in (tmp_path / "report" / "index.md").read_text()


def test_several_searches_are_drawn_together_each_study_named_by_its_search(tmp_path):
    runs = tmp_path / "runs"
    common = [f"paths.runs_dir={runs}", "executor.n_jobs=1",
              "static.episode_fn=static_episodes:landscape", "static.trials=2",
              "static.batch=2", "static.seeds=2"]  # fmt: skip
    run_static([*common, "static.name=s_u075", "obstacles.rho=0.75"], quiet=True)
    run_static([*common, "static.name=s_nu", "obstacles.placement=nonuniform"], quiet=True)
    rep = report.build([runs / "s_u075", runs / "s_nu"], out=tmp_path / "report")
    assert "static_search.png" in {p.name for p in rep.files}
    best = pd.read_csv(tmp_path / "report" / "static_best.csv")
    assert sorted(best["study"]) == ["s_nu/maze_f1", "s_u075/maze_f1"]
    assert sorted(best["placement"]) == ["nonuniform", "uniform rho 0.75"]
    assert not any("several static_best.json" in n for n in rep.notes)
