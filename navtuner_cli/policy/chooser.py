"""A trained chooser as the tuner uses it: K success estimates from an egocircle and
the decision rule over them (training: navtuner_cli.learn.chooser)."""

from __future__ import annotations

import numpy as np
import torch

from navtuner_cli.policy.networks import SupervisedNet, build_net

KIND = "chooser"


def choose(probs: np.ndarray, margin: float = 0.0) -> np.ndarray:
    """Member per row of estimated success probabilities (n, K): the argmax, member
    0 unless another's estimate is more than `margin` above member 0's."""
    probs = np.atleast_2d(np.asarray(probs, dtype=float))
    best = probs.argmax(axis=1)
    keep = probs[np.arange(len(probs)), best] <= probs[:, 0] + margin
    return np.where(keep, 0, best)



class Chooser:
    """A trained success model over K members and its decision rule."""

    def __init__(self, net: SupervisedNet, net_cfg: dict, margin: float = 0.0):
        self.net, self.net_cfg, self.margin = net, net_cfg, float(margin)
        self.net.eval()

    @property
    def k(self) -> int:
        return int(self.net_cfg["heads"][0])

    def probs(self, x: np.ndarray) -> np.ndarray:
        x = np.atleast_2d(np.asarray(x, dtype=np.float32))
        with torch.no_grad():
            return torch.sigmoid(self.net(torch.from_numpy(x))[0]).numpy()

    def choose(self, x: np.ndarray) -> np.ndarray:
        return choose(self.probs(x), self.margin)

    def state(self) -> dict:
        return {"net": self.net.state_dict()}

    @classmethod
    def from_state(cls, state: dict, net_cfg: dict, margin: float) -> Chooser:
        net = build_net(SupervisedNet, net_cfg)
        net.load_state_dict(state["net"])
        return cls(net, net_cfg, margin)
