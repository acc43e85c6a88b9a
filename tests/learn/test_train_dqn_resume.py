"""Resume after a kill: kill -9 a real training process, rerun, continue from its checkpoint."""

import csv
import os
import signal
import subprocess
import sys
import time

from navtuner_cli.pipelines.dqn_training import prepare, train
from navtuner_cli.policy import checkpoint

TINY = [
    "tuner=dqn_2d_scratch",
    "tuner.dqn.actors=1",
    "tuner.dqn.episode_timeout=6",
    "tuner.dqn.learning_starts=2",
    "tuner.dqn.batch_size=4",
    "tuner.dqn.checkpoint_every=1",
    "tuner.hidden=[16]",
]


def test_kill_9_then_rerun_resumes_from_the_checkpoint(tmp_path):
    runs = tmp_path / "runs"
    args = [*TINY, "tuner.dqn.rollouts=200", f"paths.runs_dir={runs}"]
    env = {**os.environ, "OMP_NUM_THREADS": "1"}
    code = "from navtuner_cli.cli import main; main()"
    proc = subprocess.Popen(
        [sys.executable, "-c", code, "train", "dqn", "--quiet", *args],
        env=env,
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
    )
    out = runs / "train_dqn_2d_scratch" / "models" / "dqn_2d_scratch"
    state = out / "train_state.pt"
    try:
        deadline = time.monotonic() + 25.0
        while time.monotonic() < deadline and proc.poll() is None:
            if state.is_file():  # written atomically after the first rollout
                break
            time.sleep(0.2)
        assert proc.poll() is None, "training ended before it could be killed"
        os.kill(proc.pid, signal.SIGKILL)
        proc.wait(timeout=10)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()
    assert proc.returncode == -signal.SIGKILL
    done = checkpoint.load(state)[1]["rollouts"]
    assert 1 <= done < 200
    # The rerun (same config, a smaller total so it ends soon) starts at the
    # checkpoint's rollout count, and the log holds each rollout exactly once.
    setup = prepare([*TINY, f"tuner.dqn.rollouts={done + 1}", f"paths.runs_dir={runs}"])
    summary = train(setup, plot=False)
    assert summary.resumed_from == done and summary.rollouts == done + 1
    assert sum(summary.outcomes.values()) == 1
    with open(out / "train_log.csv", newline="") as fh:
        rows = [int(r["rollout"]) for r in csv.DictReader(fh)]
    assert rows == list(range(1, done + 2))
