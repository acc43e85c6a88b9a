"""Crash safety: kill -9 of a running sweep loses only episodes in flight; a rerun completes it."""

from __future__ import annotations

import os
import signal
import sqlite3
import subprocess
import time

import pytest
from sweep_episodes import held_at_gate, make_gate, open_gate, quick
from sweep_helpers import cli_cmd, ledger_count, ledger_rows, worker_env

from navtuner_cli.experiment.ledger import Ledger
from navtuner_cli.experiment.sweep import run_sweep
from navtuner_cli.spec import EpisodeSpec

N = 60
FREE = 8  # episodes recorded before the kill


def test_resume_after_kill_9(runs, tmp_path):
    overrides = [
        f"paths.runs_dir={runs}",
        "sweep.name=killed",
        "sweep.episode_fn=sweep_episodes:gated",
        f"sweep.seeds={N}",
        "executor.n_jobs=2",
    ]
    # The first FREE episodes run; the next ones wait at the gate, so the kill comes
    # while episodes are in flight and after exactly FREE records, however slow the host.
    gate = tmp_path / "gate"
    proc = subprocess.Popen(
        cli_cmd("sweep", "--quiet", *overrides),
        env=worker_env(**make_gate(gate, FREE)),
        start_new_session=True,  # its own process group: the kill reaches the loky workers too
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
    )
    ledger = runs / "killed" / "ledger.sqlite"
    guard = time.monotonic() + 120  # a failure guard only: the wait is for the files
    try:
        while not (held_at_gate(gate) and ledger_count(ledger) >= FREE):
            assert proc.poll() is None, "the sweep ended before the kill"
            assert time.monotonic() < guard, "the sweep never reached the gate"
            time.sleep(0.02)
    finally:
        os.killpg(proc.pid, signal.SIGKILL)
        proc.wait()
        open_gate(gate)
    before = ledger_count(ledger)
    assert before == FREE  # the episodes held at the gate left no record

    db = sqlite3.connect(str(ledger))
    assert db.execute("PRAGMA integrity_check").fetchone()[0] == "ok"
    db.close()

    report = run_sweep(overrides, quiet=True)
    assert (report.skipped, report.ran, report.errors) == (before, N - before, 0)
    rows = ledger_rows(runs / "killed")
    assert len(rows) == N == len({k for k, _ in rows})
    # Every record, including those written just before the kill, is whole and correct.
    with Ledger(runs / "killed", create=False) as led:
        for rec in led.records():
            expected = quick(EpisodeSpec.from_dict(rec["spec"])).to_dict()
            got = dict(rec["result"])
            got.pop("wall_time")
            expected.pop("wall_time")
            assert got == expected


@pytest.mark.parametrize("backend", ["loky", "multiprocessing"])
def test_a_worker_killed_mid_sweep_costs_only_its_episode(runs, backend):
    """A worker dying under an episode: the sweep starts new workers and finishes. The
    episodes in flight at the loss run again, each alone: the one that kills its worker
    every time becomes an error record, the others are done, each exactly once."""
    overrides = [
        f"paths.runs_dir={runs}",
        "sweep.name=lost",
        "sweep.episode_fn=sweep_episodes:kills_worker",
        "sweep.seeds=12",
        "executor.n_jobs=2",
        f"executor.backend={backend}",
    ]
    report = run_sweep(overrides, quiet=True)
    with Ledger(runs / "lost", create=False) as led:
        recs = {rec["spec"]["seed"]: rec for rec in led.records()}
    errors = {s: r["error"] for s, r in recs.items() if r["status"] == "error"}
    assert (report.total, report.ran, report.errors, report.done_total) == (12, 12, 1, 11), errors
    assert sorted(recs) == list(range(12))
    assert recs[3]["status"] == "error" and "WorkerLost" in recs[3]["error"]
    assert all(recs[s]["status"] == "done" for s in recs if s != 3)
    # --retry-errors gives the lost episode another go (and it is lost again).
    again = run_sweep(overrides, quiet=True, retry_errors=True)
    assert (again.ran, again.errors, again.skipped) == (1, 1, 11)
