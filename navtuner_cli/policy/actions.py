"""What a DQN's actions mean: the codec between a Q network's branches and planner
parameters, shared by the learner (learn.dqn), its exploring rollouts
(learn.rollout) and the greedy tuner (tuners.learned).

Two kinds:

- `Bins` (spaces 2d and 7d): one branch per tuned parameter, one action per bin of
  it (the paper's action branching). The model's parameter input is the applied
  value of each parameter as a normalised bin index.
- `Members` (space library): one branch whose K actions are the members of a
  library (policy.library): an action applies all seven values of one member. The
  model's parameter input is the member held, as index / (K - 1). An episode starts
  on member 0, the library's best single setting.

Every codec gives `names` (one label per branch, kept in checkpoints), `sizes`
(actions per branch), `start(base)` (the parameters an episode starts with),
`current(params)` (the action the applied parameters are), `inputs(obs, current)`
(the model input), `decode(action, base)` (the parameters an action applies) and
`extra_meta()` (what a checkpoint keeps besides the names to rebuild the codec).
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from navtuner_cli import params as P
from navtuner_cli.errors import NavTunerError
from navtuner_cli.params import Params
from navtuner_cli.policy import library as lib
from navtuner_cli.policy.networks import build_inputs, join_inputs, params_indices
from navtuner_cli.vocab import LIBRARY_SPACE

MEMBER_BRANCH = "member"


class Bins:
    """One branch per parameter of `names`, one action per bin."""

    kind = "bins"

    def __init__(self, names: Sequence[str]):
        self.names = tuple(names)
        for n in self.names:
            if n not in P.BINS:
                raise NavTunerError(f"unknown tuned parameter {n!r}; choose from {list(P.NAMES)}")
        self.sizes = [len(P.BINS[n]) for n in self.names]

    def start(self, base: Params) -> Params:
        return base

    def current(self, params: Params) -> np.ndarray:
        return params_indices(params, self.names)

    def inputs(self, obs, current) -> np.ndarray:
        return build_inputs(obs, current, self.names)

    def decode(self, action, base: Params) -> Params:
        return P.decode(action, self.names, base=base)

    def extra_meta(self) -> dict:
        return {}


class Members:
    """One branch of the K members of a library table (`policy.library`)."""

    kind = "members"

    def __init__(self, table: dict, source: str = "the library"):
        self.table = lib.validate(table, source)
        self.members = lib.member_params(self.table)
        self.member_names = lib.member_names(self.table)
        self.names = (MEMBER_BRANCH,)
        self.sizes = [len(self.members)]
        # members as normalised bin indices of all seven parameters, for `current`
        scale = np.array([max(len(P.BINS[n]) - 1, 1) for n in P.NAMES], dtype=float)
        self._points = np.stack([params_indices(m, P.NAMES) / scale for m in self.members])
        self._scale = scale

    def start(self, base: Params) -> Params:
        return self.members[0]

    def current(self, params: Params) -> np.ndarray:
        """The member the applied parameters are (the nearest, in normalised bin
        indices, where a hand-set value lies between members)."""
        p = params_indices(params, P.NAMES) / self._scale
        return np.array([int(np.abs(self._points - p).sum(axis=1).argmin())], dtype=np.int64)

    def inputs(self, obs, current) -> np.ndarray:
        k = max(len(self.members) - 1, 1)
        return join_inputs(obs, np.asarray(current, dtype=np.float32) / np.float32(k))

    def decode(self, action, base: Params) -> Params:
        j = int(np.asarray(action).reshape(-1)[0])
        if not 0 <= j < len(self.members):
            raise NavTunerError(f"member {j} is not one of the library's {len(self.members)}")
        return self.members[j]

    def extra_meta(self) -> dict:
        return {"library": self.table}


def of(names_or_codec) -> Bins | Members:
    """A codec as given, or `Bins` of a sequence of parameter names."""
    if isinstance(names_or_codec, (Bins, Members)):
        return names_or_codec
    return Bins(names_or_codec)


def from_meta(meta: dict, source: str = "the checkpoint") -> Bins | Members:
    """The codec a checkpoint's metadata (or a `DQNAgent.policy_state()` snapshot)
    describes: its library's members if it keeps one, else the bins of its names."""
    if "library" in meta:
        return Members(meta["library"], f"the library inside {source}")
    return Bins(meta.get("names", ()))


def for_space(space: str, library: dict | None = None) -> Bins | Members:
    """The codec of a tuner space; space library needs its library table."""
    if space == LIBRARY_SPACE:
        if library is None:
            raise NavTunerError("space library needs a library (tuner.library=PATH)")
        return Members(library)
    return Bins(P.space(space))


def branch_names(space: str) -> tuple[str, ...]:
    """The branch labels a checkpoint of `space` records."""
    return (MEMBER_BRANCH,) if space == LIBRARY_SPACE else P.space(space)
