"""The sweep engine in-process: files written, resume, error isolation, identity, bad input."""

from __future__ import annotations

import json

import pytest
import yaml
from sweep_helpers import ledger_rows, results_by_key

from navtuner_cli.errors import NavTunerError
from navtuner_cli.experiment import sweep as sweep_mod
from navtuner_cli.experiment.ledger import Ledger
from navtuner_cli.experiment.sweep import config_hash, plan_sweep, run_sweep

GRID = "sweep.axes={robot: [kinematic, dynamic], obstacles.fraction: [0, 1.0]}"


def _ov(base, *extra, name="t"):
    return [*base, f"sweep.name={name}", GRID, "sweep.seeds=5", *extra]


def test_sweep_writes_config_meta_ledger_and_resumes(base, runs):
    report = run_sweep(_ov(base), quiet=True, command="navtuner sweep x")
    run_dir = runs / "t"
    assert (report.total, report.ran, report.skipped, report.errors) == (20, 20, 0, 0)
    assert len(ledger_rows(run_dir)) == 20
    meta = json.loads((run_dir / "meta.json").read_text())
    assert meta["n_episodes"] == 20 and meta["command"] == "navtuner sweep x"
    assert set(meta) >= {"code_version", "created", "command", "n_episodes"}
    cfg = yaml.safe_load((run_dir / "config.yaml").read_text())
    assert cfg["sweep"]["axes"]["obstacles.fraction"] == [0, 1.0]
    assert cfg["sweep"]["episode_fn"] == "sweep_episodes:quick"
    log = (run_dir / "sweep.log").read_text().splitlines()
    assert sum(ln.split()[1] == "done" for ln in log) == 20
    # The success rate reported is the ledger's: count successes by hand.
    res = results_by_key(run_dir)
    wins = sum(r["outcome"] == "success" for _, r in res.values())
    assert report.successes_total == wins and report.done_total == 20
    with Ledger(run_dir, create=False) as ledger:
        axes = {tuple(sorted(r["axes"].items())) for r in ledger.records()}
        assert (("obstacles.fraction", 1.0), ("robot", "dynamic"), ("seed", 4)) in axes

    again = run_sweep(_ov(base, "executor.n_jobs=2"), quiet=True)
    assert (again.ran, again.skipped) == (0, 20)
    assert json.loads((run_dir / "meta.json").read_text())["created"] == meta["created"]


def test_partial_resume_runs_only_missing(base, runs):
    run_sweep(_ov(base, "sweep.seeds=[0,1,2,3,4]"), quiet=True)
    run_dir = runs / "t"
    with Ledger(run_dir) as ledger:
        victims = sorted(ledger.keys())[:3]
        ledger._db.execute(f"DELETE FROM episodes WHERE key IN ({','.join('?' * 3)})", victims)
    report = run_sweep(_ov(base, "sweep.seeds=[0,1,2,3,4]"), quiet=True)
    assert (report.ran, report.skipped) == (3, 17)
    assert len(ledger_rows(run_dir)) == 20


def test_identity_ignores_executor_and_paths(base):
    from navtuner_cli.config import compose

    a = compose(_ov(base))
    b = compose(_ov(base, "executor.n_jobs=2", "paths.runs_dir=/elsewhere", "executor=dask"))
    c = compose(_ov(base, "episode.timeout=12"))
    assert config_hash(a) == config_hash(b) != config_hash(c)


def test_different_config_refused_then_forced(base, runs):
    run_sweep(_ov(base), quiet=True)
    with pytest.raises(NavTunerError, match="different config: use a new name or --force"):
        run_sweep(_ov(base, "episode.timeout=12"), quiet=True)
    assert len(ledger_rows(runs / "t")) == 20
    # A forced run that fails validation leaves the old sweep alone.
    with pytest.raises(NavTunerError):
        run_sweep(_ov(base, "episode.timeout=12", "sweep.seeds=0"), force=True, quiet=True)
    assert len(ledger_rows(runs / "t")) == 20
    report = run_sweep(_ov(base, "episode.timeout=12", "sweep.seeds=2"), force=True, quiet=True)
    assert (report.ran, report.skipped) == (8, 0)
    assert len(ledger_rows(runs / "t")) == 8


def test_error_episodes_isolated_then_retried(base, runs, monkeypatch):
    monkeypatch.delenv("SWEEP_TEST_HEALED", raising=False)
    ov = _ov(base, "sweep.episode_fn=sweep_episodes:healing", "sweep.seeds=8")
    report = run_sweep(ov, quiet=True)
    # Seeds 3 and 7 of each of the 4 cells raise.
    assert (report.ran, report.errors) == (32, 8)
    with Ledger(runs / "t", create=False) as ledger:
        errs = [r for r in ledger.records() if r["status"] == "error"]
        assert len(errs) == 8
        assert {r["axes"]["seed"] for r in errs} == {3, 7}
        assert all("RuntimeError: synthetic failure at seed" in r["error"] for r in errs)
        assert all(r["result"] is None for r in errs)
    log = (runs / "t" / "sweep.log").read_text().splitlines()
    assert sum(ln.split()[1] == "error" for ln in log) == 8

    assert run_sweep(ov, quiet=True).ran == 0  # errors are not retried by default
    monkeypatch.setenv("SWEEP_TEST_HEALED", "1")
    retried = run_sweep(ov, quiet=True, retry_errors=True)
    assert (retried.ran, retried.errors, retried.skipped) == (8, 0, 24)
    rows = ledger_rows(runs / "t")
    assert len(rows) == 32 and all(status == "done" for _, status in rows)


def test_dict_and_wrong_type_results(base, runs):
    report = run_sweep(_ov(base, "sweep.episode_fn=sweep_episodes:as_dict"), quiet=True)
    assert report.errors == 0 and report.done_total == 20
    bad = run_sweep(_ov(base, "sweep.episode_fn=sweep_episodes:wrong_type", name="w"), quiet=True)
    assert bad.errors == 20
    with Ledger(runs / "w", create=False) as ledger:
        assert "returned int" in next(ledger.records())["error"]


def test_parallel_results_equal_sequential(base, runs):
    one = run_sweep(_ov(base, "executor.n_jobs=1", "paths.runs_dir=" + str(runs / "a")), quiet=True)
    two = run_sweep(_ov(base, "executor.n_jobs=2", "paths.runs_dir=" + str(runs / "b")), quiet=True)
    assert one.ran == two.ran == 20
    assert results_by_key(runs / "a" / "t") == results_by_key(runs / "b" / "t")


@pytest.mark.parametrize(
    "extra",
    [
        ["obstacles.fractoin=0.5"],  # unknown key
        ["world=nosuchworld"],  # unknown group option
        ["executor.n_jobs=two"],  # wrong type
        ["sweep.axes={robot: []}"],  # empty grid
        ["sweep.seeds=0"],  # empty grid
        ["sweep.name=../escape"],  # bad name
        ["sweep.name=a/b"],
        ["sweep.episode_fn=sweep_episodes:nosuch"],
        ["sweep.episode_fn=nosuchmodule:fn"],
        ["executor=dask", "executor.address=tcp://127.0.0.1:9", "executor.connect_timeout=1"],
        ["executor=dask"],  # no address
    ],
)
def test_bad_input_writes_nothing(base, runs, extra):
    with pytest.raises(NavTunerError) as err:
        run_sweep(_ov(base, *extra), quiet=True)
    assert "\n" not in str(err.value)
    assert not runs.exists()


def test_unwritable_runs_dir(base, tmp_path):
    blocker = tmp_path / "file"
    blocker.write_text("x")
    with pytest.raises(NavTunerError, match="not writable"):
        plan_sweep(_ov(base, f"paths.runs_dir={blocker / 'runs'}"))


def test_failed_first_write_removes_what_it_created(base, runs, monkeypatch):
    def boom(plan, command):
        raise OSError(28, "No space left on device")

    monkeypatch.setattr(sweep_mod, "_write_files", boom)
    with pytest.raises(NavTunerError, match="No space left on device"):
        run_sweep(_ov(base), quiet=True)
    assert not runs.exists()


def test_workers_use_one_thread_each(base, runs):
    run_sweep(_ov(base, "executor.n_jobs=2", "sweep.episode_fn=sweep_episodes:thread_env"), quiet=True)
    with Ledger(runs / "t", create=False) as ledger:
        extras = [r["result"]["extra"] for r in ledger.records()]
    assert len(extras) == 20
    assert all(e == {"OMP_NUM_THREADS": "1", "NUMBA_NUM_THREADS": "1"} for e in extras)
