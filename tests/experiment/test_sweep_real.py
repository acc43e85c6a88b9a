"""A tiny sweep of the real episode (pybullet + planners): n_jobs=1 and 2 record the same."""

from __future__ import annotations

from navtuner_cli.experiment.ledger import Ledger
from navtuner_cli.experiment.sweep import run_sweep


def _results(run_dir) -> dict:
    # `extra` holds per-component wall timings; everything else must match exactly.
    with Ledger(run_dir, create=False) as ledger:
        return {
            r["key"]: {k: v for k, v in r["result"].items() if k not in ("wall_time", "extra")}
            for r in ledger.records()
        }


def test_real_episode_sweep_is_deterministic_across_workers(tmp_path):
    common = [
        "sweep.name=real",
        "sweep.axes={obstacles.fraction: [0.0, 0.5]}",
        "sweep.seeds=2",
        "episode.timeout=4.0",
    ]
    one = run_sweep([*common, f"paths.runs_dir={tmp_path / 'a'}", "executor.n_jobs=1"], quiet=True)
    two = run_sweep([*common, f"paths.runs_dir={tmp_path / 'b'}", "executor.n_jobs=2"], quiet=True)
    for report in (one, two):
        with Ledger(report.run_dir, create=False) as ledger:
            errors = [r["error"] for r in ledger.records() if r["status"] == "error"]
        assert not errors, errors[0]
    assert one.ran == two.ran == 4
    a, b = _results(tmp_path / "a" / "real"), _results(tmp_path / "b" / "real")
    assert a == b
    assert {r["obstacles_requested"] for r in a.values()} == {0, 100}
    assert all(r["path"] for r in a.values())
