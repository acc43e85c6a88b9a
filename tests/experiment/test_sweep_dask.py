"""A real dask.distributed cluster on 127.0.0.1: a scheduler and two worker processes."""

from __future__ import annotations

import json
import subprocess
import sys
import time
from pathlib import Path

import pytest
from sweep_helpers import results_by_key, worker_env

from navtuner_cli.experiment.sweep import run_sweep

DASK = str(Path(sys.executable).parent / "dask")


@pytest.fixture
def cluster(tmp_path):
    sched_file = tmp_path / "scheduler.json"
    procs = []

    # One task at a time per single-threaded worker (no task queued behind a running
    # one): a killed worker then loses only the episode it was running.
    env = {**worker_env(), "DASK_DISTRIBUTED__SCHEDULER__WORKER_SATURATION": "1.0"}

    def start(*args):
        procs.append(
            subprocess.Popen(
                [DASK, *args],
                env=env,
                cwd=tmp_path,
                stdout=subprocess.DEVNULL,
                stderr=subprocess.DEVNULL,
            )
        )

    start(
        "scheduler",
        "--host",
        "127.0.0.1",
        "--port",
        "0",
        "--no-dashboard",
        "--scheduler-file",
        str(sched_file),
    )
    deadline = time.monotonic() + 30
    while not sched_file.exists() and time.monotonic() < deadline:
        time.sleep(0.1)
    assert sched_file.exists(), "dask scheduler did not start"
    for _ in range(2):
        start(
            "worker",
            "--scheduler-file",
            str(sched_file),
            "--nthreads",
            "1",
            "--no-dashboard",
            "--host",
            "127.0.0.1",
        )
    from distributed import Client

    address = json.loads(sched_file.read_text())["address"]
    with Client(address, timeout=30) as client:
        client.wait_for_workers(2, timeout=30)
    try:
        yield address
    finally:
        for p in reversed(procs):
            p.kill()  # throwaway cluster: no graceful shutdown needed
        for p in procs:
            p.wait(timeout=10)


def test_dask_results_equal_local(cluster, tmp_path):
    common = [
        "sweep.name=dk",
        "sweep.episode_fn=sweep_episodes:quick",
        "sweep.axes={robot: [kinematic, dynamic], obstacles.fraction: [0, 0.5]}",
        "sweep.seeds=4",
    ]
    remote = run_sweep(
        [
            *common,
            f"paths.runs_dir={tmp_path / 'd'}",
            "executor=dask",
            f"executor.address={cluster}",
        ],
        quiet=True,
    )
    assert remote.executor.startswith(f"dask at {cluster} (2 workers")
    local = run_sweep(
        [*common, f"paths.runs_dir={tmp_path / 'l'}", "executor.n_jobs=1"], quiet=True
    )
    assert remote.ran == local.ran == 16
    assert results_by_key(tmp_path / "d" / "dk") == results_by_key(tmp_path / "l" / "dk")
    # Same sweep: the local rerun of the dask-made ledger resumes it.
    again = run_sweep(
        [*common, f"paths.runs_dir={tmp_path / 'd'}", "executor.n_jobs=1"], quiet=True
    )
    assert (again.ran, again.skipped) == (0, 16)


def test_a_dask_worker_lost_mid_sweep_costs_only_its_episode(cluster, tmp_path):
    """The episode at seed 3 kills whichever worker runs it: its nanny restarts the
    worker, the scheduler gives up on the task after its allowed failures, the sweep
    records it as a WorkerLost error and finishes every other episode."""
    from navtuner_cli.experiment.ledger import Ledger

    overrides = [
        f"paths.runs_dir={tmp_path / 'd'}",
        "sweep.name=lost",
        "sweep.episode_fn=sweep_episodes:kills_worker",
        "sweep.seeds=8",
        "executor=dask",
        f"executor.address={cluster}",
    ]
    report = run_sweep(overrides, quiet=True)
    with Ledger(tmp_path / "d" / "lost", create=False) as led:
        recs = {rec["spec"]["seed"]: rec for rec in led.records()}
    assert sorted(recs) == list(range(8))
    assert (report.ran, report.errors, report.done_total) == (8, 1, 7)
    assert recs[3]["status"] == "error" and "WorkerLost" in recs[3]["error"]
    assert "KilledWorker" in recs[3]["error"]
    assert all(recs[s]["status"] == "done" for s in recs if s != 3)
