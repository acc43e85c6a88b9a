"""`--plan` on sweep, collect and tune-static: what would run and how long, with
nothing run or written; and the projection's arithmetic on known rates."""

from __future__ import annotations

import sys
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).resolve().parent))

from test_sweep_cli import _run  # noqa: E402


def _written(root: Path) -> list[Path]:
    return [p for p in root.rglob("*")] if root.exists() else []


def test_sweep_plan_counts_the_grid_and_writes_nothing(tmp_path, capsys):
    runs = tmp_path / "runs"
    code, out, err = _run(["sweep", "--plan", f"paths.runs_dir={runs}", "sweep.name=p",
                           "sweep.axes={world: [maze, campus], obstacles.fraction: [0, 1.0]}",
                           "sweep.seeds=3", "episode.timeout=300"], capsys)  # fmt: skip
    assert code == 0, err
    assert out.startswith("sweep p: 12 episodes (4 cells x 3 seeds), 0 done, 12 to run")
    assert "6 episodes at evaluate:campus@300: 0.240 s each (reference)" in out
    assert "6 episodes at evaluate:maze@300: 0.343 s each (reference)" in out
    # (6 x 0.343 + 6 x 0.240) / 2 workers = 1.7 s
    assert "projected: 2 s here (2 local workers)" in out
    assert _written(runs) == []


def test_sweep_plan_counts_what_is_done(tmp_path, capsys):
    runs = tmp_path / "runs"
    base = ["sweep", f"paths.runs_dir={runs}", "sweep.name=p", "episode.timeout=4"]
    assert _run([*base, "sweep.seeds=2", "-q"], capsys)[0] == 0
    code, out, _ = _run([*base, "sweep.seeds=2", "--plan"], capsys)
    assert code == 0 and "2 episodes (1 cells x 2 seeds), 2 done, 0 to run" in out
    assert "projected: nothing to run" in out
    code, out, _ = _run([*base, "sweep.seeds=3", "--plan", "--force"], capsys)  # another grid
    assert code == 0 and "0 done, 3 to run" in out and "(replacing the sweep there)" in out


def test_the_barn_protocol_plan(tmp_path, capsys):
    runs = tmp_path / "runs"
    code, out, err = _run(["sweep", "--plan", f"paths.runs_dir={runs}", "experiment=barn",
                           "executor.n_jobs=2"], capsys)  # fmt: skip
    assert code == 0, err
    assert out.startswith("sweep barn: 500 episodes (50 cells x 10 seeds), 0 done, 500 to run")
    assert "500 episodes at evaluate:barn@100: 0.193 s each (reference)" in out
    assert "projected: 48 s here (2 local workers)" in out  # 500 x 0.193 / 2 = 48.25 s
    assert _written(runs) == []


def test_multirun_plan_is_refused(tmp_path, capsys):
    code, _, err = _run(["sweep", "--plan", "-m", "tuner=fixed,oracle"], capsys)
    assert code == 2 and "--plan plans one sweep" in err


def test_collect_and_static_plans(tmp_path, capsys):
    runs = tmp_path / "runs"
    code, out, err = _run(["collect", "--plan", f"paths.runs_dir={runs}", "collect=paper"], capsys)
    assert code == 0, err
    assert "collect collect_paper: 3000 episodes, 0 done, 3000 to run" in out
    assert "3000 episodes at collect@600: 0.336 s each" in out
    code, out, err = _run(["tune-static", "--plan", f"paths.runs_dir={runs}", "static.space=7d",
                           "static.trials=10", "static.seeds=4", "static.levels=[0.5,1.0]"], capsys)  # fmt: skip
    assert code == 0, err
    assert "2 studies x 10 trials x 4 seeds (from 20000)" in out  # per=level: one per level
    assert out.count("at most 40 episodes") == 2 and "80 episodes at static@300" in out
    assert _written(runs) == []


def test_a_dask_plan_gives_one_workers_seconds(tmp_path):
    from navtuner_cli.config import compose
    from navtuner_cli.pipelines.planning import project

    cfg = compose([f"paths.runs_dir={tmp_path}", "executor=dask", "executor.address=tcp://x:1"])
    p = project(cfg, [("maze", 300.0)] * 10)
    assert p.workers is None and p.worker_s == pytest.approx(3.43)
    assert "of one dask worker" in p.lines()[0]
