"""Neural networks of the learned tuners, the input features they read, and their inference.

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

`GreedyPolicy` is a frozen `BranchingQNet`'s fast greedy action;
`SupervisedModel` a trained `SupervisedNet` with its task, its predictions and
its checkpoint file.
"""

from __future__ import annotations

import json
from contextlib import contextmanager

import numpy as np
import torch
from torch import nn

from navtuner_cli import params as P
from navtuner_cli.errors import NavTunerError
from navtuner_cli.params import Params
from navtuner_cli.policy import checkpoint
from navtuner_cli.vocab import ARCHS, OBSERVATIONS, SUPERVISED_KINDS  # noqa: F401 - re-exported

TASKS = SUPERVISED_KINDS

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
    return join_inputs(obs, params_vector(indices, names))


def join_inputs(obs, par) -> np.ndarray:
    """Observation vectors (N, n_obs) or (n_obs,) followed by their parameter part
    (already normalised), float32."""
    obs = np.asarray(obs, dtype=np.float32)
    par = np.asarray(par, dtype=np.float32)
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


# ---------------------------------------------------------------- inference


def model_meta(kind: str, space: str, observation: str, names, net_cfg: dict, **more) -> dict:
    """The metadata every model file carries: what a tuner checks before loading it."""
    return checkpoint.standard_meta(
        kind=kind,
        space=space,
        arch=net_cfg["arch"],
        observation=observation,
        n_obs=net_cfg["n_obs"],
        names=list(names),
        net=net_cfg,
        **more,
    )


def policy_from_state(policy: dict) -> BranchingQNet:
    """A CPU, eval-mode Q network from `DQNAgent.policy_state()` data."""
    net = build_net(BranchingQNet, json.loads(policy["config"]))
    net.load_state_dict({k: torch.as_tensor(np.asarray(v)) for k, v in policy["weights"].items()})
    net.eval()
    return net


def greedy_actions(net: nn.Module, x: np.ndarray) -> np.ndarray:
    """Greedy bin index per branch for one input vector."""
    with torch.no_grad():
        qs = net(torch.from_numpy(np.asarray(x, dtype=np.float32)).unsqueeze(0))
    return np.array([int(q[0].argmax()) for q in qs], dtype=np.int64)


def greedy_batch(net: nn.Module, x: np.ndarray) -> np.ndarray:
    """Greedy bin index per branch for a batch of input vectors, (N, branches)."""
    with torch.no_grad():
        qs = net(torch.as_tensor(np.asarray(x, dtype=np.float32)))
    return torch.stack([q.argmax(dim=1) for q in qs], dim=1).numpy()


class GreedyPolicy:
    """Fast greedy inference for a trained, frozen `BranchingQNet`.

    argmax_a Q_b(s, a) = argmax_a A_b(s, a): V(s) and the mean advantage are the
    same for every action of a branch. So the advantage heads are fused into one
    matrix once, and a call is the trunk plus one matrix product, with the
    per-branch argmax in numpy.
    """

    def __init__(self, net: BranchingQNet):
        net.eval()
        self.trunk = net.trunk
        with torch.no_grad():
            self.weight = torch.cat([h.weight for h in net.advantages]).detach().clone()
            self.bias = torch.cat([h.bias for h in net.advantages]).detach().clone()
        sizes = [h.out_features for h in net.advantages]
        self.bounds = np.cumsum([0, *sizes])

    def __call__(self, x: np.ndarray) -> np.ndarray:
        with torch.no_grad():
            z = self.trunk(torch.from_numpy(np.asarray(x, dtype=np.float32)).unsqueeze(0))
            a = nn.functional.linear(z, self.weight, self.bias)[0].numpy()
        b = self.bounds
        return np.array([int(a[b[i] : b[i + 1]].argmax()) for i in range(len(b) - 1)])


def bin_span(names) -> tuple[np.ndarray, np.ndarray]:
    lo = np.array([min(P.BINS[n]) for n in names], dtype=np.float32)
    hi = np.array([max(P.BINS[n]) for n in names], dtype=np.float32)
    return lo, hi


class SupervisedModel:
    """A trained `SupervisedNet` plus what it predicts (task, parameter names)."""

    def __init__(self, net: SupervisedNet, task: str, names, net_cfg: dict, meta=None):
        if task not in TASKS:
            raise NavTunerError(f"unknown supervised task {task!r}; choose one of {list(TASKS)}")
        self.net, self.task, self.names, self.net_cfg = net, task, tuple(names), net_cfg
        self.meta = dict(meta or {})
        self._lo, self._hi = bin_span(self.names)
        self._bins = [np.asarray(P.BINS[n], dtype=np.float64) for n in self.names]

    @property
    def n_in(self) -> int:
        return self.net_cfg["n_obs"] + self.net_cfg["n_par"]

    def indices_from_outputs(self, outputs: list[torch.Tensor]) -> np.ndarray:
        """Bin index per parameter, (B, n_par), from the heads' outputs."""
        if self.task == "classifier":
            return torch.stack([o.argmax(dim=1) for o in outputs], dim=1).numpy()
        norm = torch.cat(outputs, dim=1).numpy()
        values = self._lo + norm * (self._hi - self._lo)
        out = np.empty(values.shape, dtype=np.int64)
        for j, bins in enumerate(self._bins):
            out[:, j] = np.abs(values[:, j, None] - bins[None, :]).argmin(axis=1)
        return out

    def predict_indices(self, X) -> np.ndarray:
        self.net.eval()
        with torch.no_grad():
            outputs = self.net(torch.as_tensor(np.asarray(X), dtype=torch.float32))
        return self.indices_from_outputs(outputs)

    def predict_values(self, X) -> list[dict]:
        return [
            {n: P.bin_value(n, int(i)) for n, i in zip(self.names, row, strict=True)}
            for row in self.predict_indices(X)
        ]

    def save(self, path, space: str, observation: str, **meta):
        full = model_meta(self.task, space, observation, self.names, self.net_cfg)
        full.update({k: v for k, v in self.meta.items() if k in ("metrics", "n_train", "n_val")})
        full.update(meta)
        return checkpoint.save(path, {"net": self.net.state_dict()}, full)

    @classmethod
    def load(cls, path, expect: dict | None = None) -> SupervisedModel:
        expect = dict(expect or {})
        expect.setdefault("kind", TASKS)
        state, meta = checkpoint.load(path, expect)
        try:
            net = build_net(SupervisedNet, meta["net"])
            net.load_state_dict(state["net"])
        except (KeyError, TypeError, RuntimeError) as exc:
            first = str(exc).strip().splitlines()[0] if str(exc).strip() else type(exc).__name__
            raise NavTunerError(
                f"checkpoint {path} does not fit its own metadata: {first}"
            ) from None
        net.eval()
        return cls(net, meta["kind"], meta["names"], meta["net"], meta)
