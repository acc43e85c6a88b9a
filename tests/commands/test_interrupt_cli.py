"""Ctrl-C (SIGINT to the whole process group, as a terminal sends it) in every long
command: workers stop, nothing is half-written, one line says how to go on, exit 130."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

TESTS = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(TESTS / "experiment"))
sys.path.insert(0, str(TESTS / "learn"))

from sweep_episodes import held_at_gate, make_gate  # noqa: E402
from sweep_helpers import ledger_rows  # noqa: E402
from test_sweep_cli import _run  # noqa: E402
from test_train_dqn_cli import TINY  # noqa: E402


def _env(**extra: str) -> dict:
    env = dict(os.environ)
    paths = [str(TESTS / "commands"), str(TESTS / "experiment"), str(TESTS / "learn")]
    env["PYTHONPATH"] = os.pathsep.join([*paths, env.get("PYTHONPATH", "")])
    env["OMP_NUM_THREADS"] = "1"
    env.update(extra)
    return env


def interrupt_when(
    args: list[str], ready, timeout: float = 300.0, env: dict | None = None
) -> tuple[int, str, str]:
    """Run `navtuner ARGS` in its own process group (`env`: more environment), send
    SIGINT to the group once `ready()` holds; (exit code, stdout, stderr). Fails if it
    ends first or any process of the group outlives it by 15 s (a worker left running).
    `timeout` only guards against a command that never gets ready."""
    proc = subprocess.Popen(
        [sys.executable, "-c", "from navtuner_cli.cli import main; main()", *args],
        env=_env(**(env or {})),
        start_new_session=True,
        # A shell's background job inherits SIGINT ignored, and so would the command
        # (Python keeps an ignored SIGINT ignored): give it a terminal's default.
        preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL),
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )
    try:
        deadline = time.monotonic() + timeout
        while not ready():
            assert proc.poll() is None, f"ended before the interrupt: {proc.communicate()}"
            assert time.monotonic() < deadline, "never got ready to interrupt"
            time.sleep(0.05)
        os.killpg(proc.pid, signal.SIGINT)
        out, err = proc.communicate(timeout=180)
        gone = time.monotonic() + 15
        while time.monotonic() < gone:
            try:
                os.killpg(proc.pid, 0)
            except ProcessLookupError:
                break
            time.sleep(0.1)
        else:
            raise AssertionError("a process of the interrupted command is still running")
    finally:
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGKILL)
            proc.wait()
    return proc.returncode, out, err


def error_line(err: str) -> str:
    lines = [ln for ln in err.strip().splitlines() if ln.strip()]
    assert len(lines) == 1 and "Traceback" not in err, err
    return lines[0]


def _records(run_dir: Path) -> int:
    try:
        return len(ledger_rows(run_dir))
    except Exception:  # noqa: BLE001 - not created yet, or mid-creation
        return 0


@pytest.mark.parametrize("backend", ["loky", "multiprocessing"])
def test_sweep_ctrl_c_keeps_finished_episodes_and_resumes(tmp_path, capsys, backend):
    run = tmp_path / "runs" / "cc"
    args = [
        f"paths.runs_dir={tmp_path / 'runs'}",
        "sweep.name=cc",
        "sweep.episode_fn=sweep_episodes:gated",
        "sweep.seeds=60",
        "executor.n_jobs=2",
        f"executor.backend={backend}",
    ]
    # Four episodes run, the next wait at the gate: Ctrl-C comes with episodes in
    # flight and exactly four recorded, on a host of any speed. (The gate never opens:
    # the interrupt must stop the waiting workers.)
    gate = make_gate(tmp_path / "gate", 4)
    code, out, err = interrupt_when(
        ["sweep", "-q", *args],
        lambda: held_at_gate(tmp_path / "gate") and _records(run) >= 4,
        env=gate,
    )
    assert code == 130 and out == ""
    line = error_line(err)
    assert line.startswith("interrupted: finished episodes are kept in the ledger;")
    assert "`navtuner sweep -q paths.runs_dir=" in line and "runs the rest" in line
    before = _records(run)
    assert before == 4  # the episodes in flight left no record
    code, out, _ = _run(["sweep", "-q", *args], capsys)  # no gate here: all run
    assert code == 0 and f"{60 - before} done, {before} skipped, 0 errors" in out
    keys = [k for k, _ in ledger_rows(run)]
    assert len(keys) == len(set(keys)) == 60


def test_collect_ctrl_c_writes_no_outputs_and_resumes(tmp_path, capsys):
    run = tmp_path / "runs" / "cc"
    args = [
        f"paths.runs_dir={tmp_path / 'runs'}",
        "collect.name=cc",
        "collect.rhos=[0.75,1.5]",
        "collect.runs=2",
        "collect.bins.max_depth=[1.5,3.0,4.5]",
        "collect.bins.planner_frequency=[0.25,1.0]",
        "collect.episode_fn=interrupt_episodes:gated_crafted",
        "executor.n_jobs=2",
    ]
    gate = make_gate(tmp_path / "gate", 2)
    code, out, err = interrupt_when(
        ["collect", "-q", *args],
        lambda: held_at_gate(tmp_path / "gate") and _records(run / "max_depth") >= 2,
        env=gate,
    )
    assert code == 130
    assert error_line(err).startswith("interrupted: finished episodes are kept in the ledger;")
    assert not any((run / f).exists() for f in ("dataset.npz", "best_values.json"))
    before = _records(run / "max_depth")
    assert before == 2
    code, out, err = _run(["collect", "-q", *args, "executor.n_jobs=1"], capsys)
    assert code == 0, err
    assert f"{12 - before} done, {before} skipped" in out
    assert (run / "dataset.npz").is_file() and (run / "best_values.json").is_file()


@pytest.fixture
def crafted_collection(tmp_path):
    """dataset.npz and best_values.json of a stand-in collection (no simulation)."""
    from test_collect import crafted_overrides

    from navtuner_cli.pipelines.collection import run_collect

    runs = tmp_path / "runs"
    run_collect(crafted_overrides(runs), quiet=True)
    return runs, runs / "crafted"


def test_train_supervised_ctrl_c_saves_nothing_of_the_interrupted_model(crafted_collection):
    runs, run = crafted_collection
    args = [
        "train", "supervised", "-q", f"paths.runs_dir={runs}", "collect.name=crafted",
        "tuner=classifier_linear", "tuner.supervised.epochs=1000000",
    ]  # fmt: skip
    out_dir = run / "models" / "classifier_linear"
    code, out, err = interrupt_when(args, lambda: any(out_dir.glob(".train_log.csv.*")))
    assert code == 130, err
    line = error_line(err)
    assert line.startswith("interrupted: classifier_linear was not saved;")
    assert "trains again" in line
    assert not (run / "models").exists()  # no model, no log, no empty folders


def test_report_ctrl_c_leaves_the_previous_report(tmp_path, capsys):
    from test_report_cli import synthetic

    run = synthetic.write_run(tmp_path / "eval", synthetic.eval_episodes(), synthetic.eval_errors())
    dest = tmp_path / "rep"
    code, _, err = _run(["report", str(run), "--out", str(dest)], capsys)
    assert code == 0, err
    before = {p.name: p.stat().st_mtime_ns for p in dest.iterdir()}
    code, out, err = interrupt_when(
        ["report", str(run), "--out", str(dest), "--format", "png,pdf,svg"],
        lambda: any(tmp_path.glob(".rep.partial-*/*.csv")),
    )
    assert code == 130
    assert error_line(err).startswith("interrupted: no report file was changed;")
    assert {p.name: p.stat().st_mtime_ns for p in dest.iterdir()} == before
    assert not list(tmp_path.glob(".rep.partial-*"))


TINY_DQN = [
    "tuner=dqn_2d_scratch",
    *(o for o in TINY if not o.startswith("tuner.dqn.rollouts=")),
    "tuner.dqn.checkpoint_every=1",
]


@pytest.mark.slow  # real rollouts in two actor processes
def test_train_dqn_ctrl_c_stops_the_actors_and_resumes(tmp_path):
    from navtuner_cli.pipelines.dqn_training import prepare, train
    from navtuner_cli.policy import checkpoint

    runs = tmp_path / "runs"
    out_dir = runs / "train_dqn_2d_scratch" / "models" / "dqn_2d_scratch"
    state = out_dir / "train_state.pt"
    args = ["train", "dqn", "-q", *TINY_DQN, "tuner.dqn.rollouts=200", f"paths.runs_dir={runs}"]
    code, out, err = interrupt_when(args, state.is_file, timeout=600)
    assert code == 130
    line = error_line(err)
    assert line.startswith("interrupted: `navtuner train dqn -q tuner=dqn_2d_scratch")
    assert line.endswith("resumes from the last checkpoint (one every 1 rollouts)")
    assert not [p for p in out_dir.iterdir() if p.name.startswith(".")]  # no temporary files
    done = checkpoint.load(state)[1]["rollouts"]
    assert 1 <= done < 200
    setup = prepare([*TINY_DQN, f"tuner.dqn.rollouts={done + 1}", f"paths.runs_dir={runs}"])
    summary = train(setup, plot=False)
    assert summary.resumed_from == done and summary.rollouts == done + 1


def test_reproduce_ctrl_c_records_no_unfinished_unit_and_says_how_to_go_on(tmp_path):
    import json

    out = tmp_path / "study"
    col = out / "collect_smoke" / "max_depth"
    code, _, err = interrupt_when(
        ["reproduce", "--scale", "smoke", "--out", str(out), "-q", "executor.n_jobs=2"],
        lambda: _records(col) >= 2,
    )
    assert code == 130
    last = err.strip().splitlines()[-1]
    assert last.startswith("interrupted: finished units are recorded in") and "reproduce" in last
    assert "Traceback" not in err
    state = json.loads((out / "reproduce.json").read_text())
    assert state["scale"] == "smoke" and state["units"] == {}  # the collection did not finish
    assert not (out / "collect_smoke" / "dataset.npz").exists()
