"""Neural networks of the learned tuners, and the input features they read.

Input of every model: the observation vector (egocircle, 512 normalised ranges,
or the raw depth scan normalised by its no-return value) followed by the
currently applied parameters of the tuner's space as normalised bin indices
(index / (bins - 1), in [0, 1]). `Trunk` turns that vector into features:

- linear: the identity (heads on top make the whole model linear);
- mlp: fully connected layers with ReLU (`hidden` widths);
- cnn: 1-D convolutions with ReLU over the observation, circular padding for
  the egocircle (it wraps around at +-pi) and zero padding for the scan (a 60 deg
  field of view does not), adaptive average pooling, then the parameters are
  concatenated and fully connected ReLU layers follow.

`SupervisedNet` puts one head per parameter on a trunk (bin logits for a
classifier, one value for a regressor); `BranchingQNet` is the action-branching
Q network: a value head plus one advantage head per parameter, both in
`nn.ModuleList`s so they are trained and saved with the module.
"""

from __future__ import annotations

from contextlib import contextmanager

import numpy as np
import torch
from torch import nn

from navtuner_cli import params as P
from navtuner_cli.errors import NavTunerError
from navtuner_cli.params import Params

ARCHS = ("linear", "mlp", "cnn")
OBSERVATIONS = ("egocircle", "scan")

# Convolution stack of the cnn trunk: (out_channels, kernel, stride) per layer.
CONV_LAYERS = ((16, 7, 2), (32, 5, 2), (32, 5, 2))
CONV_POOL = 8  # pooled length per channel after the convolutions


# ---------------------------------------------------------------- features


def obs_vector(egocircle, scan, kind: str, scan_scale: float) -> np.ndarray:
    """The observation part of a model input (float32, values in [0, 1]).

    `egocircle` is already normalised by `tuners.base.OBS_RANGE`; the raw scan
    [m] is divided by `scan_scale` (the sensor's no-return value, range_max + 1).
    NaN readings count as no return (1).
    """
    if kind == "egocircle":
        v = np.asarray(egocircle, dtype=np.float32).reshape(-1)
    elif kind == "scan":
        v = np.asarray(scan, dtype=np.float32).reshape(-1) / np.float32(scan_scale)
    else:
        raise NavTunerError(
            f"unknown tuner.observation {kind!r}; choose one of {list(OBSERVATIONS)}"
        )
    # fmin maps NaN to the upper bound; maximum then clips below.
    return np.maximum(np.fmin(v, np.float32(1.0)), np.float32(0.0))


_BIN_ARRAYS = {n: np.asarray(b, dtype=float) for n, b in P.BINS.items()}


def params_indices(params: Params, names) -> np.ndarray:
    """Bin indices of the applied parameters `names` (nearest bin: values between
    bins, e.g. a hand-set planner value, still give a valid input)."""
    return np.array(
        [int(np.abs(_BIN_ARRAYS[n] - getattr(params, n)).argmin()) for n in names],
        dtype=np.int64,
    )


def params_vector(indices, names) -> np.ndarray:
    """Normalised bin indices, index / (bins - 1), float32 (...,len(names))."""
    scale = np.array([len(P.BINS[n]) - 1 for n in names], dtype=np.float32)
    return np.asarray(indices, dtype=np.float32) / scale


def build_inputs(obs, indices, names) -> np.ndarray:
    """Model inputs: observation vectors (N, n_obs) or (n_obs,) and bin indices
    (N, len(names)) or (len(names),) concatenated, float32."""
    obs = np.asarray(obs, dtype=np.float32)
    par = params_vector(indices, names)
    if obs.ndim == 1:
        return np.concatenate([obs, par.reshape(-1)])
    return np.concatenate([obs, par.reshape(len(obs), -1)], axis=1)


# ---------------------------------------------------------------- networks


def _check_arch(arch: str) -> str:
    if arch not in ARCHS:
        raise NavTunerError(f"unknown tuner.arch {arch!r}; choose one of {list(ARCHS)}")
    return arch


def _mlp(n_in: int, hidden) -> tuple[nn.Module, int]:
    layers: list[nn.Module] = []
    for width in hidden:
        layers += [nn.Linear(n_in, int(width)), nn.ReLU()]
        n_in = int(width)
    return nn.Sequential(*layers), n_in


class Trunk(nn.Module):
    """Shared feature extractor; input (B, n_obs + n_par), output (B, n_out)."""

    def __init__(self, arch: str, n_obs: int, n_par: int, hidden=(256, 128), circular=True):
        super().__init__()
        self.arch = _check_arch(arch)
        self.n_obs, self.n_par = int(n_obs), int(n_par)
        hidden = [int(h) for h in hidden]
        if arch == "linear":
            self.body = nn.Identity()
            self.n_out = self.n_obs + self.n_par
        elif arch == "mlp":
            if not hidden:
                raise NavTunerError("tuner.hidden must list at least one width for arch=mlp")
            self.body, self.n_out = _mlp(self.n_obs + self.n_par, hidden)
        else:
            convs: list[nn.Module] = []
            c_in = 1
            mode = "circular" if circular else "zeros"
            for c_out, k, s in CONV_LAYERS:
                convs += [
                    nn.Conv1d(c_in, c_out, k, stride=s, padding=k // 2, padding_mode=mode),
                    nn.ReLU(),
                ]
                c_in = c_out
            convs += [nn.AdaptiveAvgPool1d(CONV_POOL), nn.Flatten()]
            self.conv = nn.Sequential(*convs)
            # The parameters join after the convolutions: they are not a signal
            # on the circle.
            self.body, self.n_out = _mlp(c_in * CONV_POOL + self.n_par, hidden)

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        if self.arch != "cnn":
            return self.body(x)
        obs, par = x[:, : self.n_obs], x[:, self.n_obs :]
        feat = self.conv(obs.unsqueeze(1))
        return self.body(torch.cat([feat, par], dim=1))


def make_trunk(arch: str, n_obs: int, n_par: int = 0, hidden=(256, 128), circular=True) -> Trunk:
    return Trunk(arch, n_obs, n_par, hidden, circular)


class SupervisedNet(nn.Module):
    """Trunk + one head per parameter: bin logits (classifier) or a value (regressor)."""

    def __init__(self, arch, n_obs, n_par, head_sizes, hidden=(256, 128), circular=True):
        super().__init__()
        self.trunk = make_trunk(arch, n_obs, n_par, hidden, circular)
        self.heads = nn.ModuleList(nn.Linear(self.trunk.n_out, int(k)) for k in head_sizes)

    def forward(self, x: torch.Tensor) -> list[torch.Tensor]:
        z = self.trunk(x)
        return [head(z) for head in self.heads]


class BranchingQNet(nn.Module):
    """Action-branching dueling Q network (Tavakoli et al., 2018).

    Q_b(s, a) = V(s) + A_b(s, a) - mean_a' A_b(s, a') for every branch b (one
    tuned parameter per branch, one action per bin).
    """

    def __init__(self, arch, n_obs, n_par, branch_sizes, hidden=(256, 128), circular=True):
        super().__init__()
        self.trunk = make_trunk(arch, n_obs, n_par, hidden, circular)
        self.value = nn.Linear(self.trunk.n_out, 1)
        self.advantages = nn.ModuleList(nn.Linear(self.trunk.n_out, int(k)) for k in branch_sizes)

    def forward(self, x: torch.Tensor) -> list[torch.Tensor]:
        z = self.trunk(x)
        v = self.value(z)
        out = []
        for head in self.advantages:
            a = head(z)
            out.append(v + a - a.mean(dim=1, keepdim=True))
        return out


def net_config(arch, n_obs, n_par, heads, hidden, circular) -> dict:
    """Plain-data description of a network, stored in checkpoint metadata."""
    return {
        "arch": _check_arch(str(arch)),
        "n_obs": int(n_obs),
        "n_par": int(n_par),
        "heads": [int(h) for h in heads],
        "hidden": [int(h) for h in hidden],
        "circular": bool(circular),
    }


def build_net(cls, config: dict) -> nn.Module:
    """A `SupervisedNet` or `BranchingQNet` from `net_config` data."""
    return cls(
        config["arch"],
        config["n_obs"],
        config["n_par"],
        config["heads"],
        hidden=config["hidden"],
        circular=config["circular"],
    )


@contextmanager
def seeded(seed: int):
    """Seed torch's global generator for weight initialisation, and restore it
    afterwards, so building a model never disturbs other draws."""
    with torch.random.fork_rng(devices=[]):
        torch.manual_seed(int(seed))
        yield
