"""`navtuner train supervised`, end to end on a tiny real collection.

collect (2 rho x 2 bins x 2 seeds per parameter, 10 s episodes) -> best_values.json
-> train supervised (--all, then one preset) -> `navtuner run` with the trained
classifier and with the oracle on those best values.
"""

from __future__ import annotations

import csv
import json

import numpy as np
import pytest
from cli_run import run_cli as _run  # noqa: E402

from navtuner_cli import params as P
from navtuner_cli.vocab import SUPERVISED_PRESETS

TINY = [
    "collect=smoke",
    "collect.name=tiny",
    "collect.timeout=10",
    "executor.n_jobs=2",
]


@pytest.fixture(scope="module")
def tiny(tmp_path_factory):
    """A real collection: 2 parameters x 2 rho x 2 bins x 2 seeds = 16 episodes."""
    from navtuner_cli.pipelines.collection import run_collect

    runs = tmp_path_factory.mktemp("train") / "runs"
    report = run_collect([f"paths.runs_dir={runs}", *TINY], quiet=True)
    assert report.errors == 0
    return runs, report


def test_tiny_collect_outputs(tiny):
    runs, report = tiny
    run = runs / "tiny"
    assert [r.done_total for _, r in report.sweeps] == [8, 8]
    table = json.loads((run / "best_values.json").read_text())
    assert table["rhos"] == [0.75, 1.5]
    assert set(table["parameters"]) == {"max_depth", "planner_frequency"}
    assert all(v in (1.5, 3.0) for v in table["parameters"]["max_depth"]["best"])
    assert all(v in (0.25, 1.0) for v in table["parameters"]["planner_frequency"]["best"])
    with np.load(run / "dataset.npz") as z:
        # 10 s episodes: observations at 2, 4, 6, 8 s unless the episode ended first.
        n = len(z["rho"])
        assert 16 <= n <= 64 and n == report.n_samples
        assert set(np.unique(z["t"]).tolist()) <= {2.0, 4.0, 6.0, 8.0}
        assert z["X_ego"].shape == (n, 512) and z["X_scan"].shape == (n, 128)
        assert z["X_ego"].min() >= 0.0 and z["X_ego"].max() <= 1.0
        assert z["X_ego"].min() < 1.0  # the maze walls are seen


def test_train_all_then_run_classifier_and_oracle(tiny, capsys):
    runs, _ = tiny
    run = runs / "tiny"
    base = [f"paths.runs_dir={runs}", "collect.name=tiny", "tuner.supervised.epochs=1"]
    code, out, err = _run(["train", "supervised", "-q", "--all", *base], capsys)
    assert code == 0, err
    lines = out.strip().splitlines()
    assert [ln.split(":")[0] for ln in lines] == list(SUPERVISED_PRESETS)
    for preset in SUPERVISED_PRESETS:
        d = run / "models" / preset
        assert sorted(p.name for p in d.iterdir()) == ["model.pt", "train_log.csv"]

    code, out, err = _run(
        ["train", "supervised", "-q", *base, "tuner=classifier_mlp", "tuner.supervised.epochs=4"],
        capsys,
    )
    assert code == 0, err
    assert "classifier_mlp: classifier mlp on egocircle" in out and "ran all 4 epochs" in out
    with open(run / "models" / "classifier_mlp" / "train_log.csv") as fh:
        rows = list(csv.DictReader(fh))
    assert [int(r["epoch"]) for r in rows] == [1, 2, 3, 4]
    assert list(rows[0]) == [
        "epoch",
        "train_loss",
        "val_loss",
        "val_acc_max_depth",
        "val_acc_planner_frequency",
        "stop",
    ]
    assert [r["stop"] for r in rows] == ["", "", "", "ran all 4 epochs"]
    assert all(0.0 <= float(r["val_acc_max_depth"]) <= 1.0 for r in rows)
    # Validation holds out whole collect episodes (seed 0: the config's default).
    from navtuner_cli.learn.supervised import validation_split
    from navtuner_cli.policy import checkpoint

    _, meta = checkpoint.load(run / "models" / "classifier_mlp" / "model.pt")
    with np.load(run / "dataset.npz") as z:
        episodes = z["episode"]
    val, _ = validation_split(len(episodes), 0.2, np.random.default_rng(0), episodes)
    assert meta["n_val"] == len(val) and meta["n_train"] == len(episodes) - len(val)

    model = run / "models" / "classifier_mlp" / "model.pt"
    episode = ["obstacles.count=200", "obstacles.rho=0.75", "episode.timeout=6", "seed=5"]
    code, out, err = _run(
        ["run", "--json", "tuner=classifier_mlp", f"tuner.model={model}", *episode], capsys
    )
    assert code == 0, err
    result = json.loads(out)
    assert result["tuner"] == "classifier_mlp"
    acted = [row for row in result["param_trace"] if row["t"] > 0]
    assert acted and all(row["max_depth"] in P.BINS["max_depth"] for row in acted)

    table = json.loads((run / "best_values.json").read_text())
    code, out, err = _run(
        [
            "run",
            "--json",
            "tuner=oracle",
            f"tuner.best_values={run / 'best_values.json'}",
            *episode,
        ],
        capsys,
    )
    assert code == 0, err
    result = json.loads(out)
    acted = [row for row in result["param_trace"] if row["t"] > 0]
    assert acted
    # The oracle applies the rho 0.75 curve wherever the uniform obstacles are.
    assert acted[0]["max_depth"] == table["parameters"]["max_depth"]["best"][0]
    assert acted[0]["planner_frequency"] == table["parameters"]["planner_frequency"]["best"][0]


@pytest.mark.parametrize(
    "extra, message",
    [
        (["tuner=classifier_mlp", "tuner.space=7d"], "has no best values of selection_cost"),
        (["tuner=fixed"], "not a supervised tuner"),
        (["--all", "tuner=regressor_cnn"], "--all trains the six supervised presets"),
        (["tuner=classifier_mlp", "tuner.arch=rnn"], "tuner.arch must be one of linear, mlp, cnn"),
    ],
)
def test_refused_training_writes_nothing(tiny, capsys, extra, message):
    runs, _ = tiny
    before = sorted(p.relative_to(runs) for p in runs.rglob("*"))
    code, _, err = _run(["train", "supervised", "-q", f"--data={runs / 'tiny'}", *extra], capsys)
    assert code == 2 and message in err and len(err.strip().splitlines()) == 1
    assert sorted(p.relative_to(runs) for p in runs.rglob("*")) == before


def test_missing_collect_output_exit_2(tmp_path, capsys):
    runs = tmp_path / "runs"
    code, _, err = _run(
        ["train", "supervised", f"paths.runs_dir={runs}", "tuner=classifier_mlp"], capsys
    )
    assert code == 2 and "no collected dataset at" in err and "navtuner collect" in err
    assert len(err.strip().splitlines()) == 1 and not runs.exists()
    (tmp_path / "half").mkdir()
    np.savez(tmp_path / "half" / "dataset.npz", rho=np.zeros(1), param_names=np.asarray(P.NAMES))
    code, _, err = _run(
        ["train", "supervised", f"--data={tmp_path / 'half'}", "tuner=classifier_mlp"], capsys
    )
    assert code == 2 and "unreadable dataset" in err
    assert sorted(p.name for p in (tmp_path / "half").iterdir()) == ["dataset.npz"]


def test_patience_stops_training_and_the_log_and_summary_say_where(tiny, capsys):
    runs, _ = tiny
    run = runs / "tiny"
    # A learning rate far too large: the validation loss stops falling within a few epochs.
    base = [f"paths.runs_dir={runs}", "collect.name=tiny", "tuner=classifier_mlp",
            "tuner.supervised.epochs=40", "tuner.supervised.lr=0.5"]  # fmt: skip
    code, out, err = _run(["train", "supervised", "-q", *base, "tuner.supervised.patience=2"],
                          capsys)  # fmt: skip
    assert code == 0, err
    with open(run / "models" / "classifier_mlp" / "train_log.csv") as fh:
        rows = list(csv.DictReader(fh))
    n = len(rows)
    val = [float(r["val_loss"]) for r in rows]
    kept = int(np.argmin(val)) + 1
    reason = f"stopped at epoch {n}: no val-loss gain for 2 epochs"
    assert n < 40 and n == kept + 2
    assert [r["stop"] for r in rows] == [""] * (n - 1) + [reason]
    assert f"{reason}, kept epoch {kept} (lowest val loss)" in out
    from navtuner_cli.policy import checkpoint

    _, meta = checkpoint.load(run / "models" / "classifier_mlp" / "model.pt")
    assert meta["stop"] == {"epoch": n, "early": True, "reason": reason}
    assert (meta["best_epoch"], meta["epochs_run"]) == (kept, n)

    # No validation split: nothing to watch, every epoch runs, and the summary says so.
    code, out, err = _run(["train", "supervised", "-q", *base, "tuner.supervised.epochs=3",
                           "tuner.supervised.patience=1", "tuner.supervised.val_fraction=0"],
                          capsys)  # fmt: skip
    assert code == 0, err
    assert "ran all 3 epochs (patience 1 unused: no validation split)" in out
    assert "kept epoch 3 (the last: no validation split)" in out
