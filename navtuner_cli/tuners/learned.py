"""Model-backed tuners: supervised (classifier / regressor) and DQN (greedy).

Each loads a checkpoint (`tuner.model=PATH`, or the newest
runs/**/models/<tuner.name>/model.pt) whose metadata must match the tuner
config: kind, parameter space, architecture, observation type and, at
`reset`, the observation size of the episode (egocircle bins or scan columns).

`act` builds the model input from the observation (egocircle or scan, plus the
applied parameters of the space as normalised bin indices) and runs one
no-grad CPU forward pass. Torch is limited to one thread: episodes already run
one per process, and for a network this small thread start-up costs more than
it saves.
"""

from __future__ import annotations

import numpy as np
import torch

from navtuner_cli import params as P
from navtuner_cli.errors import NavTunerError
from navtuner_cli.params import Params, planner_params
from navtuner_cli.policy import actions, checkpoint
from navtuner_cli.policy.networks import (
    BranchingQNet,
    GreedyPolicy,
    SupervisedModel,
    build_inputs,
    build_net,
    obs_vector,
    params_indices,
)
from navtuner_cli.spec import TunerSpec
from navtuner_cli.tuners.base import Observation, TunerContext
from navtuner_cli.tuners.lookup import model_path


def expected_obs_size(observation: str, context: TunerContext) -> int:
    if observation == "egocircle":
        return int(context.spec.planner.egocircle_bins)
    return int(context.spec.sensor.rays)


class _ModelTuner:
    """Shared input handling; subclasses set `self.names`, `self.n_obs` and `_indices`."""

    def __init__(self, spec: TunerSpec, runs_dir="runs"):
        self.name = spec.name
        self.observation = spec.observation
        self.space = spec.space
        self.path = model_path(spec, runs_dir)
        self.expect = {
            "kind": spec.kind,
            "space": spec.space,
            "arch": spec.arch,
            "observation": spec.observation,
        }
        self.names: tuple[str, ...] = actions.branch_names(spec.space)
        self.n_obs = 0
        self._scan_scale = 1.0

    def reset(self, context: TunerContext) -> Params:
        torch.set_num_threads(1)
        n = expected_obs_size(self.observation, context)
        if n != self.n_obs:
            raise NavTunerError(
                f"model {self.path} reads {self.n_obs} {self.observation} values, "
                f"this episode gives {n}"
            )
        # The no-return reading, range_max + 1, is the largest a scan holds.
        self._scan_scale = float(context.spec.sensor.range_max) + 1.0
        return planner_params(context.spec.planner)

    def observation_vector(self, observation: Observation) -> np.ndarray:
        obs = obs_vector(
            observation.egocircle, observation.scan, self.observation, self._scan_scale
        )
        if obs.shape[0] != self.n_obs:
            raise NavTunerError(
                f"observation has {obs.shape[0]} {self.observation} values, model {self.path} "
                f"reads {self.n_obs}"
            )
        return obs

    def inputs(self, observation: Observation) -> np.ndarray:
        obs = self.observation_vector(observation)
        return build_inputs(obs, params_indices(observation.params, self.names), self.names)

    def act(self, observation: Observation) -> Params:
        idx = self._indices(self.inputs(observation))
        return P.decode(idx, self.names, base=observation.params)

    def _indices(self, x: np.ndarray) -> np.ndarray:
        raise NotImplementedError


class SupervisedTuner(_ModelTuner):
    """Classifier (argmax bin) or regressor (value snapped to the nearest bin)."""

    def __init__(self, spec: TunerSpec, runs_dir="runs"):
        super().__init__(spec, runs_dir)
        self.model = SupervisedModel.load(self.path, self.expect)
        self._check_names(self.model.names)
        self.n_obs = int(self.model.net_cfg["n_obs"])

    def _check_names(self, names) -> None:
        if tuple(names) != self.names:
            raise NavTunerError(
                f"model {self.path} tunes {list(names)}, space {self.space} is {list(self.names)}"
            )

    def _indices(self, x: np.ndarray) -> np.ndarray:
        with torch.no_grad():
            outputs = self.model.net(torch.from_numpy(x).unsqueeze(0))
        return self.model.indices_from_outputs(outputs)[0]


class DQNTuner(_ModelTuner):
    """Greedy branching-DQN policy: the action with the largest Q in every branch
    (a bin per parameter, or for space library the member of the library the
    checkpoint keeps; an episode then starts on member 0)."""

    def __init__(self, spec: TunerSpec, runs_dir="runs"):
        super().__init__(spec, runs_dir)
        state, meta = checkpoint.load(self.path, self.expect)
        if tuple(meta.get("names", ())) != self.names:
            raise NavTunerError(
                f"model {self.path} tunes {meta.get('names')}, space {self.space} is "
                f"{list(self.names)}"
            )
        try:
            self.actions = actions.from_meta(meta, str(self.path))
            self.net = build_net(BranchingQNet, meta["net"])
            self.net.load_state_dict(state["online"])
        except (KeyError, TypeError, RuntimeError) as exc:
            first = str(exc).strip().splitlines()[0] if str(exc).strip() else type(exc).__name__
            raise NavTunerError(
                f"checkpoint {self.path} does not fit its metadata: {first}"
            ) from None
        self.net.eval()
        self.policy = GreedyPolicy(self.net)
        self.meta = meta
        self.n_obs = int(meta["net"]["n_obs"])
        self.held: list[int] = []  # first branch's action per decision (space library: the member)

    def reset(self, context: TunerContext) -> Params:
        self.held = []
        return self.actions.start(super().reset(context))

    def inputs(self, observation: Observation) -> np.ndarray:
        obs = self.observation_vector(observation)
        return self.actions.inputs(obs, self.actions.current(observation.params))

    def act(self, observation: Observation) -> Params:
        idx = self._indices(self.inputs(observation))
        self.held.append(int(idx[0]))
        return self.actions.decode(idx, observation.params)

    def _indices(self, x: np.ndarray) -> np.ndarray:
        return self.policy(x)

    def record(self) -> dict:
        """For space library, what the episode's result keeps: how many decisions
        held each member (the first 2 s, before any decision, are member 0's)."""
        if self.actions.kind != "members":
            return {}
        names = self.actions.member_names
        counts = np.bincount(np.asarray(self.held, dtype=np.int64), minlength=len(names))
        return {"members": {n: int(c) for n, c in zip(names, counts, strict=True)}}
