"""The per-episode chooser: which library member to hold, from the first observation.

A library (navtuner_cli.policy.library) holds K fixed settings; member 0 is the
best single one. The chooser tuner applies member 0 from the start, and at its
first call (t = one tuner period, 2 s) picks the member to hold for the rest of
the episode from the egocircle it sees there.

Training data, one row per training problem: the egocircle of member 0's episode
at its first tuner call (exactly what the chooser sees, since it drives member 0
until then) and the success of every member on that problem (each member run on
the same problems). The model is a multi-label success classifier: K logits, one
sigmoid per member, binary cross-entropy against the K outcomes, so it estimates
P(member j succeeds | first observation). The choice is the member with the
largest estimate, and member 0 unless another beats it by `margin`.

The validation split is a seeded permutation of the problems (each problem is one
row, so no drive sits on both sides). The kept model is the epoch of lowest
validation loss, with early stopping after `patience` epochs without a gain.
Held-out quality is reported in success terms, not only as a loss: the success
rate of the chosen members on the validation problems against member 0's and the
hindsight best-of-K's (an upper bound no chooser passes).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import torch
from torch import nn

from navtuner_cli.errors import NavTunerError
from navtuner_cli.policy.chooser import KIND, Chooser, choose  # noqa: F401 - re-exported
from navtuner_cli.policy.networks import SupervisedNet, build_net, net_config, seeded
from navtuner_cli.stats import auc


@dataclass
class ChooserSettings:
    arch: str = "mlp"
    hidden: tuple[int, ...] = (64,)
    epochs: int = 300
    lr: float = 1e-3
    weight_decay: float = 1e-3
    batch_size: int = 64
    val_fraction: float = 0.25
    patience: int = 30
    margin: float = 0.0  # another member must beat member 0's estimate by this much


def split(n: int, val_fraction: float, seed: int) -> tuple[np.ndarray, np.ndarray]:
    """(train, validation) row indices: a seeded permutation of `n` problems."""
    order = np.random.default_rng([int(seed), 11]).permutation(n)
    n_val = int(round(val_fraction * n))
    if n_val < 1 or n - n_val < 1:
        raise NavTunerError(f"{n} problems cannot be split {val_fraction:g} for validation")
    return np.sort(order[n_val:]), np.sort(order[:n_val])


def outcome_of(choices: np.ndarray, y: np.ndarray) -> dict:
    """Success rates on problems with outcomes `y` (n, K) when `choices` are held:
    the chosen members', member 0's, the hindsight best-of-K, and how often each
    member was chosen."""
    y = np.asarray(y, dtype=bool)
    got = y[np.arange(len(y)), choices]
    return {
        "n": int(len(y)),
        "sr_chosen": float(got.mean()),
        "sr_member0": float(y[:, 0].mean()),
        "sr_best_of_k": float(y.any(axis=1).mean()),
        "chosen_share": [float((choices == j).mean()) for j in range(y.shape[1])],
    }


def _loss(net, x, y) -> float:
    with torch.no_grad():
        return float(nn.functional.binary_cross_entropy_with_logits(net(x)[0], y))


def train(x: np.ndarray, y: np.ndarray, settings: ChooserSettings, seed: int = 0, log=None):
    """(Chooser, metrics, history) trained on first observations `x` (n, n_obs) and
    member outcomes `y` (n, K). `history`: one dict per epoch (train and validation
    loss, validation success of the choices); `metrics`: the kept epoch, why training
    stopped and `outcome_of` on the validation problems."""
    x = np.asarray(x, dtype=np.float32)
    y = np.asarray(y, dtype=bool)
    if x.ndim != 2 or y.ndim != 2 or len(x) != len(y):
        raise NavTunerError(f"chooser data must be (n, obs) and (n, K), got {x.shape} and {y.shape}")
    if y.shape[1] < 2:
        raise NavTunerError("a chooser needs a library of at least 2 members")
    tr, va = split(len(x), settings.val_fraction, seed)
    cfg = net_config(settings.arch, x.shape[1], 0, [y.shape[1]], settings.hidden, True)
    with seeded(seed):
        net = build_net(SupervisedNet, cfg)
    opt = torch.optim.Adam(net.parameters(), lr=settings.lr, weight_decay=settings.weight_decay)
    xt, yt = torch.from_numpy(x[tr]), torch.from_numpy(y[tr].astype(np.float32))
    xv, yv = torch.from_numpy(x[va]), torch.from_numpy(y[va].astype(np.float32))
    gen = torch.Generator().manual_seed(int(seed))
    best, best_epoch, best_state, history = float("inf"), -1, None, []
    stop = "epochs"
    for epoch in range(settings.epochs):
        net.train()
        for idx in torch.randperm(len(xt), generator=gen).split(settings.batch_size):
            opt.zero_grad()
            loss = nn.functional.binary_cross_entropy_with_logits(net(xt[idx])[0], yt[idx])
            loss.backward()
            opt.step()
        net.eval()
        val = _loss(net, xv, yv)
        chooser = Chooser(net, cfg, settings.margin)
        row = {"epoch": epoch, "train_loss": _loss(net, xt, yt), "val_loss": val,
               "val_sr_chosen": outcome_of(chooser.choose(x[va]), y[va])["sr_chosen"]}  # fmt: skip
        history.append(row)
        if log is not None:
            log(row)
        if val < best - 1e-6:
            best, best_epoch = val, epoch
            best_state = {k: v.detach().clone() for k, v in net.state_dict().items()}
        elif epoch - best_epoch >= settings.patience:
            stop = "patience"
            break
    net.load_state_dict(best_state)
    chooser = Chooser(net, cfg, settings.margin)
    metrics = {
        "kept_epoch": best_epoch,
        "epochs_run": len(history),
        "stop": stop,
        "val_loss": best,
        "train": outcome_of(chooser.choose(x[tr]), y[tr]),
        "validation": outcome_of(chooser.choose(x[va]), y[va]),
    }
    return chooser, metrics, history


def cross_validated(x, y, settings: ChooserSettings, seed: int = 0, folds: int = 4) -> dict:
    """How well the first observation predicts which member succeeds, out of sample:
    every problem scored by a chooser trained on the other folds (seeded folds).

    - auc_success[j]: AUC of member j's estimate for its own success;
    - auc_discordant[j] (j > 0): on the problems where exactly one of member 0 and
      member j succeeds, AUC of (estimate j - estimate 0) for "j is the one": what
      a chooser needs, since elsewhere its choice changes nothing;
    - outcome: `outcome_of` the out-of-fold choices, beside member 0 and best-of-K."""
    x = np.asarray(x, dtype=np.float32)
    y = np.asarray(y, dtype=bool)
    order = np.random.default_rng([int(seed), 17]).permutation(len(x))
    probs = np.zeros(y.shape, dtype=float)
    for f in range(folds):
        test = np.sort(order[f::folds])
        train_rows = np.setdiff1d(np.arange(len(x)), test)
        model, _, _ = train(x[train_rows], y[train_rows], settings, seed=seed * folds + f)
        probs[test] = model.probs(x[test])
    k = y.shape[1]
    disc = []
    for j in range(1, k):
        only = y[:, j] != y[:, 0]
        disc.append(auc(probs[only, j] - probs[only, 0], y[only, j]))
    return {
        "folds": int(folds),
        "auc_success": [auc(probs[:, j], y[:, j]) for j in range(k)],
        "auc_discordant": disc,
        "discordant": [int((y[:, j] != y[:, 0]).sum()) for j in range(1, k)],
        "outcome": outcome_of(choose(probs, settings.margin), y),
    }
