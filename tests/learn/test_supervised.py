"""Supervised tuners on arrays: learn a separable mapping, snap to bins, log, save."""

import numpy as np
import pytest
import torch

from navtuner_cli import params as P
from navtuner_cli.errors import NavTunerError
from navtuner_cli.learn.supervised import (
    EarlyStop,
    labels_to_targets,
    train_supervised,
    validation_split,
)
from navtuner_cli.policy.networks import SupervisedModel, build_inputs

NAMES = P.SPACE_2D
RHOS = (0.75, 1.0, 1.25, 1.5)
BEST = {0.75: (1.5, 1.0), 1.0: (2.5, 0.5), 1.25: (3.5, 0.25), 1.5: (4.0, 0.25)}


def synthetic(n=480, n_obs=32, seed=0):
    """Egocircle-like samples: density class k has near obstacles in sector k of
    4 (linearly separable, and every label is linear in the sector means), the
    labels are the best values of that class's rho; applied parameters random."""
    rng = np.random.default_rng(seed)
    k = rng.integers(0, len(RHOS), size=n)
    obs = 0.8 + rng.normal(0.0, 0.02, (n, n_obs))
    width = n_obs // len(RHOS)
    for j in range(len(RHOS)):
        rows = k == j
        obs[rows, j * width : (j + 1) * width] -= 0.6
    applied = np.stack([rng.integers(0, 10, n), rng.integers(0, 5, n)], axis=1)
    X = build_inputs(np.clip(obs, 0, 1), applied, NAMES)
    y = np.array([BEST[RHOS[j]] for j in k])
    return X, y


@pytest.mark.parametrize("arch", ["linear", "mlp", "cnn"])
@pytest.mark.parametrize("task", ["classifier", "regressor"])
def test_learns_a_separable_mapping(arch, task):
    X, y = synthetic()
    log = []
    model, metrics = train_supervised(
        X,
        y,
        NAMES,
        arch,
        task,
        epochs=40,
        lr=1e-2,
        batch_size=64,
        val_fraction=0.25,
        seed=0,
        log=log.append,
        hidden=[32, 16],
    )
    final = metrics["final"]
    assert final["val/accuracy/max_depth"] >= 0.95
    assert final["val/accuracy/planner_frequency"] >= 0.95
    assert metrics["n_val"] == 120 and metrics["n_train"] == 360
    assert len(log) == 40 and log[-1] == metrics["last"] and log[metrics["best_epoch"] - 1] == final
    assert log[-1]["losses/train"] < log[0]["losses/train"]
    # Fresh samples: every prediction is a bin, and the right one.
    Xt, yt = synthetic(n=100, seed=1)
    pred = model.predict_values(Xt)
    got = np.array([[p["max_depth"], p["planner_frequency"]] for p in pred])
    assert np.mean(np.all(got == yt, axis=1)) >= 0.95


def test_regressor_snaps_to_the_nearest_bin():
    X, y = synthetic(n=40)
    model, _ = train_supervised(X, y, NAMES, "linear", "regressor", epochs=1, val_fraction=0.0)
    # Normalised outputs: d_LA 0.52 -> 1 + 0.52 * 4.5 = 3.34 m -> bin 3.5 (index 5);
    # f_GP 0.3 -> 1/16 + 0.3 * 15/16 = 0.344 Hz -> bin 0.25 (index 2);
    # out-of-span outputs clamp to the end bins.
    outputs = [torch.tensor([[0.52], [-0.4]]), torch.tensor([[0.3], [1.7]])]
    assert model.indices_from_outputs(outputs).tolist() == [[5, 2], [0, 4]]
    idx = model.predict_indices(X)
    assert idx.dtype == np.int64
    assert np.all((idx[:, 0] >= 0) & (idx[:, 0] < 10) & (idx[:, 1] >= 0) & (idx[:, 1] < 5))


def test_labels():
    y = np.array([[1.5, 1.0], [4.0, 0.25]])
    assert labels_to_targets(y, NAMES, "classifier").tolist() == [[1, 4], [6, 2]]
    np.testing.assert_allclose(
        labels_to_targets(y, NAMES, "regressor"), [[0.5 / 4.5, 1.0], [3.0 / 4.5, 0.2]], rtol=1e-6
    )
    with pytest.raises(NavTunerError, match="not one of its bins"):
        labels_to_targets(np.array([[1.7, 1.0]]), NAMES, "classifier")
    with pytest.raises(NavTunerError, match="labels must be"):
        labels_to_targets(np.array([1.5, 1.0]), NAMES, "classifier")


def test_validation_split_is_seeded():
    X, y = synthetic(n=60)
    _, a = train_supervised(X, y, NAMES, "linear", "classifier", epochs=2, seed=4)
    _, b = train_supervised(X, y, NAMES, "linear", "classifier", epochs=2, seed=4)
    assert a["history"] == b["history"]


def test_validation_split_holds_out_whole_episodes():
    # 30 episodes of uneven length: 1..30 samples each (465 samples).
    groups = np.repeat([f"ep{k}" for k in range(30)], np.arange(1, 31))
    val, train = validation_split(len(groups), 0.2, np.random.default_rng(3), groups)
    assert len(val) + len(train) == len(groups)
    assert set(groups[val]).isdisjoint(groups[train])
    # Groups are added until the fraction is reached: at most one group over it.
    assert 0.2 * len(groups) <= len(val) < 0.2 * len(groups) + 30
    again, _ = validation_split(len(groups), 0.2, np.random.default_rng(3), groups)
    other, _ = validation_split(len(groups), 0.2, np.random.default_rng(4), groups)
    assert np.array_equal(val, again) and not np.array_equal(val, other)
    # Two episodes: one on each side, whatever the fraction.
    two = np.array(["a"] * 9 + ["b"])
    val, train = validation_split(10, 0.9, np.random.default_rng(0), two)
    assert len(set(two[val])) == 1 and len(set(two[train])) == 1
    with pytest.raises(NavTunerError, match="group labels"):
        validation_split(5, 0.2, np.random.default_rng(0), groups[:4])


def test_bad_inputs():
    X, y = synthetic(n=20)
    with pytest.raises(NavTunerError, match="20 inputs but 19 labels"):
        train_supervised(X, y[:19], NAMES, "linear", "classifier", epochs=1)
    with pytest.raises(NavTunerError, match="unknown supervised task"):
        train_supervised(X, y, NAMES, "linear", "ranker", epochs=1)
    with pytest.raises(NavTunerError, match="tuner.arch"):
        train_supervised(X, y, NAMES, "rnn", "classifier", epochs=1)


def test_save_and_load(tmp_path):
    X, y = synthetic(n=80)
    model, _ = train_supervised(X, y, NAMES, "cnn", "classifier", epochs=3, hidden=[8])
    path = model.save(tmp_path / "model.pt", space="2d", observation="egocircle")
    loaded = SupervisedModel.load(path, {"space": "2d", "arch": "cnn"})
    np.testing.assert_array_equal(loaded.predict_indices(X), model.predict_indices(X))
    assert loaded.meta["n_train"] == model.meta["n_train"]
    assert "val/accuracy/max_depth" in loaded.meta["metrics"]
    with pytest.raises(NavTunerError, match="arch='cnn'"):
        SupervisedModel.load(path, {"arch": "mlp"})


def test_keeps_the_epoch_with_the_lowest_validation_loss():
    # Labels unrelated to the inputs: a wide MLP memorises the training half and
    # its validation loss rises after the first epochs.
    rng = np.random.default_rng(99)
    X, _ = synthetic(n=200, n_obs=32, seed=3)
    y = np.array([BEST[RHOS[j]] for j in rng.integers(0, 4, len(X))])
    model, m = train_supervised(
        X, y, NAMES, "mlp", "classifier", epochs=40, lr=3e-3, batch_size=16,
        val_fraction=0.5, seed=5, hidden=(256, 256),
    )  # fmt: skip
    val = [h["losses/val"] for h in m["history"]]
    assert m["best_epoch"] == int(np.argmin(val)) + 1 < len(val)
    assert m["final"]["losses/val"] == min(val) < m["last"]["losses/val"]
    assert model.meta["best_epoch"] == m["best_epoch"]
    # The returned weights are that epoch's: recompute its validation loss.
    val_idx, _ = validation_split(len(X), 0.5, np.random.default_rng(5))
    t = torch.from_numpy(labels_to_targets(y, NAMES, "classifier"))[val_idx]
    with torch.no_grad():
        out = model.net(torch.from_numpy(X[val_idx]))
    loss = torch.stack([torch.nn.functional.cross_entropy(o, t[:, j]) for j, o in enumerate(out)]).mean()
    assert float(loss) == pytest.approx(min(val), rel=1e-5)


# --- early stopping ---------------------------------------------------------------------


def _stops(losses, patience, min_delta=0.0):
    """The epoch EarlyStop ends a crafted validation-loss sequence at (None: never)."""
    rule = EarlyStop(patience, min_delta)
    for epoch, loss in enumerate(losses, start=1):
        if rule.step(epoch, loss):
            return epoch
    return None


def test_early_stop_ends_patience_epochs_after_the_last_gain():
    # best at epoch 3; epochs 4-6 are no gain (equal is not lower): stop at 3 + 3
    losses = [1.0, 0.8, 0.5, 0.6, 0.5, 0.7, 0.9, 0.4]
    assert _stops(losses, patience=3) == 6
    assert _stops(losses, patience=1) == 4
    assert _stops(losses, patience=5) is None  # epoch 8 gains before 3 + 5


def test_early_stop_never_stops_while_improving_and_none_never_stops():
    falling = [1.0 / k for k in range(1, 50)]
    assert _stops(falling, patience=1) is None
    assert _stops([1.0, 2.0, 3.0, 4.0] * 10, patience=None) is None


def test_early_stop_min_delta_needs_a_big_enough_gain():
    # 0.5 -> 0.49 is a gain of 0.01 < 0.05: not one, so epoch 2 stays the last gain
    losses = [1.0, 0.5, 0.49, 0.48, 0.47]
    assert _stops(losses, patience=2) is None
    assert _stops(losses, patience=2, min_delta=0.05) == 4


def _val_disagrees():
    """A separable problem whose held-out half has the opposite labels (the best values
    of the mirrored rho): the better the net fits the training half, the worse its
    validation loss, which rises every epoch after the first few."""
    X, y = synthetic(n=240, seed=3)
    kw = dict(epochs=30, lr=1e-3, batch_size=16, val_fraction=0.5, seed=5)
    val, _ = validation_split(len(X), 0.5, np.random.default_rng(5))  # the split train uses
    mirror = {BEST[r]: BEST[RHOS[-1 - i]] for i, r in enumerate(RHOS)}
    y = y.copy()
    y[val] = [mirror[tuple(v)] for v in y[val]]
    return X, y, kw


def test_training_stops_patience_epochs_after_the_best_and_keeps_the_best():
    X, y, kw = _val_disagrees()
    full, m_full = train_supervised(X, y, NAMES, "mlp", "classifier", **kw)
    rows = []
    model, m = train_supervised(X, y, NAMES, "mlp", "classifier", patience=4, log=rows.append,
                                **kw)  # fmt: skip
    best = m_full["best_epoch"]
    assert best + 4 < 30  # the crafted problem peaks early: there is something to stop
    # Same seed, same epochs up to the stop: the same best epoch, and training ends
    # exactly `patience` epochs after it.
    assert m["best_epoch"] == best
    assert len(m["history"]) == len(rows) == best + 4
    assert m["stop"] == {
        "epoch": best + 4, "early": True,
        "reason": f"stopped at epoch {best + 4}: no val-loss gain for 4 epochs",
    }  # fmt: skip
    assert model.meta["stop"] == m["stop"] and model.meta["epochs"] == best + 4
    val = [h["losses/val"] for h in m["history"]]
    assert val == [h["losses/val"] for h in m_full["history"][: best + 4]]
    assert all(v >= val[best - 1] for v in val[best:])  # no gain after the best
    # The kept weights are the best epoch's, the same as the full run's.
    for a, b in zip(model.net.state_dict().values(), full.net.state_dict().values(), strict=True):
        assert torch.equal(a, b)


def test_null_patience_runs_every_epoch():
    X, y, kw = _val_disagrees()
    _, m = train_supervised(X, y, NAMES, "mlp", "classifier", **{**kw, "epochs": 12})
    assert len(m["history"]) == 12
    assert m["stop"] == {"epoch": 12, "early": False, "reason": "ran all 12 epochs"}


def test_patience_without_a_validation_split_runs_every_epoch_and_says_so():
    X, y, kw = _val_disagrees()
    _, m = train_supervised(X, y, NAMES, "mlp", "classifier", patience=1,
                            **{**kw, "epochs": 6, "val_fraction": 0.0})  # fmt: skip
    assert len(m["history"]) == 6 and m["best_epoch"] == 6
    assert m["stop"]["reason"] == "ran all 6 epochs (patience 1 unused: no validation split)"


def test_patience_larger_than_the_epochs_left_is_no_early_stop():
    X, y, kw = _val_disagrees()
    _, m = train_supervised(X, y, NAMES, "mlp", "classifier", patience=3,
                            **{**kw, "epochs": 3, "lr": 10.0})  # fmt: skip
    assert len(m["history"]) == 3 and m["stop"]["early"] is False


@pytest.mark.parametrize("patience", [0, -1, 2.5, True])
def test_bad_patience_is_refused(patience):
    X, y, kw = _val_disagrees()
    with pytest.raises(NavTunerError, match="patience must be an integer >= 1"):
        train_supervised(X, y, NAMES, "mlp", "classifier", patience=patience, **kw)
