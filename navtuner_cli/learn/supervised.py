"""Supervised tuners trained on arrays: classifiers and regressors over the bins.

Inputs `X` are model inputs built by `models.build_inputs` (observation vector
followed by the normalised bin indices of the applied parameters); labels are
the best values (REFERENCE section 5) of the parameters `names` for the
density each sample was recorded in.

- classifier: one head of bin logits per parameter, cross-entropy averaged
  over the heads;
- regressor: one output per parameter, MSE on the value normalised to [0, 1]
  over the parameter's bin span; a prediction is snapped to the nearest bin
  (`params.nearest_bin`) in value space.

The validation split is a seeded permutation of whole episodes when `groups`
(the episode of each sample) is given, so samples 2 s apart on one drive never
sit on both sides of it; of single samples otherwise. Every epoch logs train loss,
validation loss and validation accuracy per parameter (a regressor's accuracy is
that of its snapped bins). With a validation split, the returned model is the
epoch with the lowest validation loss (the networks overfit: the paper-scale
classifier CNN reached train loss 0.13 against validation loss 1.45 at its
last epoch); without one, the last epoch.

Early stopping (`patience`): training ends after `patience` epochs in a row whose
validation loss is not at least `min_delta` below the lowest one so far, i.e.
`patience` epochs after the last gain; the kept model is still the epoch of lowest
validation loss. Without a validation split there is nothing to watch and every
epoch runs; `metrics["stop"]` says which of these happened.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
import torch
from torch import nn

from navtuner_cli import params as P
from navtuner_cli.errors import NavTunerError
from navtuner_cli.policy.networks import (
    TASKS,
    SupervisedModel,
    SupervisedNet,
    bin_span,
    build_net,
    net_config,
    seeded,
)


def labels_to_targets(y_values, names, task: str) -> np.ndarray:
    """Training targets from best values (N, n_par): bin indices (classifier,
    values must lie on bins) or values normalised to [0, 1] (regressor)."""
    y = np.asarray(y_values, dtype=np.float64)
    if y.ndim != 2 or y.shape[1] != len(names):
        raise NavTunerError(
            f"labels must be (samples, {len(names)}) for {list(names)}, got {y.shape}"
        )
    if not np.all(np.isfinite(y)):
        raise NavTunerError("labels contain NaN or infinite values")
    if task == "classifier":
        return np.stack(
            [[P.bin_index(n, v) for v in y[:, j]] for j, n in enumerate(names)], axis=1
        ).astype(np.int64)
    lo, hi = bin_span(names)
    return ((y - lo) / (hi - lo)).astype(np.float32)


def validation_split(n: int, val_fraction: float, rng: np.random.Generator, groups=None):
    """(val_idx, train_idx): about `val_fraction` of `n` samples held out.

    With `groups` (one label per sample, e.g. its episode) whole groups are held
    out, in a seeded random order, until they hold the fraction; at least one
    group stays on each side when there are two or more."""
    if groups is None:
        order = rng.permutation(n)
        n_val = int(round(val_fraction * n))
        if val_fraction > 0 and n >= 2:
            n_val = min(max(n_val, 1), n - 1)
        return order[:n_val], order[n_val:]
    groups = np.asarray(groups)
    if len(groups) != n:
        raise NavTunerError(f"{n} inputs but {len(groups)} group labels")
    names, inverse, counts = np.unique(groups, return_inverse=True, return_counts=True)
    order = rng.permutation(len(names))
    held = np.zeros(len(names), dtype=bool)
    if val_fraction > 0 and len(names) >= 2:
        want = val_fraction * n
        cum = np.cumsum(counts[order])
        k = int(np.searchsorted(cum, want - 1e-9)) + 1  # groups until the fraction is reached
        k = min(max(k, 1), len(names) - 1)
        held[order[:k]] = True
    val = held[inverse]
    return np.flatnonzero(val), np.flatnonzero(~val)


def train_supervised(
    X,
    y_values,
    params_names,
    arch: str,
    task: str,
    epochs: int = 60,
    lr: float = 1e-3,
    batch_size: int = 128,
    val_fraction: float = 0.2,
    seed: int = 0,
    log: Callable[[dict], None] | None = None,
    *,
    n_obs: int | None = None,
    hidden=(256, 128),
    circular: bool = True,
    optimizer: str = "adam",
    momentum: float = 0.9,
    weight_decay: float = 0.0,
    groups=None,
    patience: int | None = None,
    min_delta: float = 0.0,
) -> tuple[SupervisedModel, dict]:
    """Fit a classifier or regressor; returns (model, metrics).

    `X` is (N, n_obs + len(params_names)); `n_obs` defaults to that split.
    `metrics` = {"history": [per-epoch dicts], "final": the kept epoch's dict,
    "best_epoch", "last": the last epoch's dict, "n_train", "n_val", "stop": how
    training ended (`stop_info`)}; `log` receives each per-epoch dict as it is
    computed. `patience` (None: off) and `min_delta` stop training early.
    """
    if task not in TASKS:
        raise NavTunerError(f"unknown supervised task {task!r}; choose one of {list(TASKS)}")
    names = tuple(params_names)
    X = np.asarray(X, dtype=np.float32)
    if X.ndim != 2 or len(X) == 0:
        raise NavTunerError(
            f"training inputs must be a non-empty (samples, features) array, got {X.shape}"
        )
    n_par = len(names)
    n_obs = X.shape[1] - n_par if n_obs is None else int(n_obs)
    if n_obs <= 0 or n_obs + n_par != X.shape[1]:
        raise NavTunerError(f"inputs have {X.shape[1]} features, expected n_obs + {n_par}")
    targets = labels_to_targets(y_values, names, task)
    if len(targets) != len(X):
        raise NavTunerError(f"{len(X)} inputs but {len(targets)} labels")
    if not 0.0 <= val_fraction < 1.0:
        raise NavTunerError(f"val_fraction must lie in [0, 1), got {val_fraction}")
    if patience is not None and (
        isinstance(patience, bool) or not isinstance(patience, int | np.integer) or patience < 1
    ):
        raise NavTunerError(f"patience must be an integer >= 1 or None, got {patience!r}")
    if not min_delta >= 0.0:
        raise NavTunerError(f"min_delta must be >= 0, got {min_delta}")

    rng = np.random.default_rng(seed)
    val_idx, train_idx = validation_split(len(X), val_fraction, rng, groups)
    n_val = len(val_idx)

    heads = [len(P.BINS[n]) for n in names] if task == "classifier" else [1] * n_par
    cfg = net_config(arch, n_obs, n_par, heads, hidden, circular)
    with seeded(seed):
        net = build_net(SupervisedNet, cfg)
    model = SupervisedModel(net, task, names, cfg)
    if optimizer == "adam":
        opt = torch.optim.Adam(net.parameters(), lr=lr, weight_decay=weight_decay)
    elif optimizer == "sgd":
        opt = torch.optim.SGD(net.parameters(), lr=lr, momentum=momentum, weight_decay=weight_decay)
    else:
        raise NavTunerError(f"unknown optimizer {optimizer!r}; use adam or sgd")

    Xt = torch.from_numpy(X)
    Tt = torch.from_numpy(targets)

    def loss_of(outputs, t):
        if task == "classifier":
            return torch.stack(
                [nn.functional.cross_entropy(o, t[:, j]) for j, o in enumerate(outputs)]
            ).mean()
        return nn.functional.mse_loss(torch.cat(outputs, dim=1), t)

    true_idx = (
        targets
        if task == "classifier"
        else np.stack(
            [
                [P.nearest_bin(n, v) for v in np.asarray(y_values)[:, j]]
                for j, n in enumerate(names)
            ],
            axis=1,
        )
    )
    history = []
    best_loss, best_epoch, best_state = float("inf"), 0, None
    stopper = EarlyStop(patience, min_delta)
    early = False
    for epoch in range(1, int(epochs) + 1):
        net.train()
        perm = train_idx[rng.permutation(len(train_idx))]
        total, count = 0.0, 0
        for start in range(0, len(perm), int(batch_size)):
            b = torch.from_numpy(perm[start : start + int(batch_size)])
            loss = loss_of(net(Xt[b]), Tt[b])
            opt.zero_grad(set_to_none=True)
            loss.backward()
            opt.step()
            total += float(loss.detach()) * len(b)
            count += len(b)
        row = {"epoch": epoch, "losses/train": total / max(count, 1)}
        if n_val:
            net.eval()
            vb = torch.from_numpy(val_idx)
            with torch.no_grad():
                outputs = net(Xt[vb])
                row["losses/val"] = float(loss_of(outputs, Tt[vb]))
            pred = model.indices_from_outputs(outputs)
            for j, n in enumerate(names):
                row[f"val/accuracy/{n}"] = float(np.mean(pred[:, j] == true_idx[val_idx, j]))
            if row["losses/val"] < best_loss:
                best_loss, best_epoch = row["losses/val"], epoch
                best_state = {k: v.detach().clone() for k, v in net.state_dict().items()}
            stop = stopper.step(epoch, row["losses/val"])
        else:
            stop = False  # nothing to watch: every epoch runs
        history.append(row)
        if log is not None:
            log(row)
        if stop and epoch < int(epochs):  # stopping at the last epoch is running them all
            early = True
            break
    if best_state is not None:
        net.load_state_dict(best_state)
    else:
        best_epoch = len(history)
    net.eval()
    metrics = {
        "history": history,
        "final": history[best_epoch - 1] if history else {},
        "best_epoch": int(best_epoch),
        "last": history[-1] if history else {},
        "n_train": int(len(train_idx)),
        "n_val": int(n_val),
        "stop": stop_info(len(history), early, patience, n_val),
    }
    model.meta = {
        "metrics": metrics["final"],
        "best_epoch": metrics["best_epoch"],
        "epochs": len(history),
        "n_train": metrics["n_train"],
        "n_val": n_val,
        "stop": metrics["stop"],
    }
    return model, metrics


class EarlyStop:
    """The early-stopping rule over validation losses, one epoch at a time.

    An epoch is a gain when its loss is below the lowest so far by at least
    `min_delta` (0: any strictly lower loss); `step` is True once `patience` epochs
    in a row have passed without one, i.e. at epoch (last gain + patience). With
    `patience` None it is never True."""

    def __init__(self, patience: int | None, min_delta: float = 0.0):
        self.patience = patience
        self.min_delta = float(min_delta)
        self.best = float("inf")
        self.gain_epoch = 0  # the last epoch that was a gain (0: none yet)

    def step(self, epoch: int, loss: float) -> bool:
        if loss < self.best and self.best - loss >= self.min_delta:
            self.best, self.gain_epoch = loss, epoch
        return self.patience is not None and epoch - self.gain_epoch >= self.patience


def stop_info(ran: int, early: bool, patience: int | None, n_val: int) -> dict:
    """How a training ended: {"epoch": the last epoch run, "early": stopped before
    `epochs`, "reason": one line for logs and summaries}."""
    if early:
        reason = f"stopped at epoch {ran}: no val-loss gain for {patience} epochs"
    else:
        reason = f"ran all {ran} epochs"
        if patience is not None and not n_val:
            reason += f" (patience {patience} unused: no validation split)"
    return {"epoch": int(ran), "early": bool(early), "reason": reason}
