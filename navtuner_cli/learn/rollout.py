"""DQN rollouts: one training episode in an actor process, transitions out.

An actor receives plain data only (the episode spec as a dict, a policy
snapshot from `DQNAgent.policy_state()`, the learner's step count and a seed),
runs one episode with an `ExploringTuner` and returns its transitions as numpy
arrays plus a summary, so any process can run any rollout.

Transitions (REFERENCE section 6). Decision k at sim time 2k s records the
model input x_k and the action a_k (one bin index per branch). At decision k+1
the transition (x_k, a_k, r_k, x_{k+1}, done=False) is closed with
r_k = -(distance from the robot to the reference path at that moment). When
the episode ends, the last decision's transition gets the same distance term at
the final pose plus the terminal reward (+1000 l_min / l on success, -1000 on
collision, timeout or stuck) and done=True. An episode that ends before its
first decision yields no transition.

Exploration is per branch: with probability epsilon a branch takes a uniform
bin, else its greedy bin. Epsilon is fixed per rollout by the learner (from the
rollout's index in the training budget); 0 gives the greedy policy.

Warm start: an expert labels every decision: for a tuner of bins, the
best-value curves read at the robot's true local rho (as the oracle tuner
does); for a tuner of library members (space library, `policy.actions.Members`),
one fixed member, the library's best single setting. With `expert_drives` the
expert's actions are also the actions taken (behaviour-cloning rollouts).
"""

from __future__ import annotations

import math

import numpy as np

from navtuner_cli import params as P
from navtuner_cli.learn.dqn import step_reward, terminal_reward
from navtuner_cli.nav.reference import distance_to_path
from navtuner_cli.params import Params, planner_params
from navtuner_cli.policy import actions
from navtuner_cli.policy.networks import obs_vector, params_indices
from navtuner_cli.spec import EpisodeSpec
from navtuner_cli.tuners.base import Observation, TunerContext


class ExploringTuner:
    """Epsilon-greedy branching-DQN tuner that records its transitions.

    `names`: the tuned parameters, or a `policy.actions` codec; `policy` maps a
    model input vector to greedy actions (a `dqn.GreedyPolicy`); `expert` labels
    each decision: a `tuners.oracle.BestValueCurves` (bins: the best-value bins)
    or, for library members, the index of the member it always picks.
    """

    def __init__(
        self,
        names,
        policy,
        epsilon: float,
        rng: np.random.Generator,
        observation: str = "egocircle",
        expert=None,
        expert_drives: bool = False,
    ):
        if expert_drives and expert is None:
            raise ValueError("expert_drives needs an expert")
        self.name = "dqn_explore"
        self.codec = actions.of(names)
        self.names = self.codec.names
        self.sizes = list(self.codec.sizes)
        self.policy, self.epsilon = policy, float(epsilon)
        self.rng, self.observation = rng, observation
        self.expert, self.expert_drives = expert, expert_drives

    def reset(self, context: TunerContext) -> Params:
        self.reference = np.asarray(context.reference, dtype=float).reshape(-1, 2)
        self.goal = np.asarray(context.world.goal, dtype=float)[:2]
        self.world = context.world
        self.base = self.codec.start(planner_params(context.spec.planner))
        self._scan_scale = float(context.spec.sensor.range_max) + 1.0
        self.xs: list[np.ndarray] = []  # model input at each decision
        self.actions: list[np.ndarray] = []
        self.rewards: list[float] = []  # reward of decision k, known at decision k + 1
        self.labels: list[np.ndarray] = []  # expert bins at each decision
        return self.base

    def distance(self, xy) -> float:
        """Distance [m] to the reference path (to the goal if there is none)."""
        if self.reference.shape[0] == 0:
            return float(np.hypot(*(np.asarray(xy, dtype=float)[:2] - self.goal)))
        return float(distance_to_path(np.asarray(xy, dtype=float)[:2], self.reference)[0])

    def expert_bins(self, pose) -> np.ndarray:
        """Best-value bins at the true local density; the planner's configured
        values where the curves say nothing (no density, or a parameter they lack).
        For library members: the expert's member."""
        if self.codec.kind == "members":
            return np.array([int(self.expert)], dtype=np.int64)
        idx = params_indices(self.base, self.names)
        values = self.expert.values_at(float(self.world.density_at(float(pose[0]), float(pose[1]))))
        for i, name in enumerate(self.names):
            if values is not None and name in values:
                idx[i] = P.nearest_bin(name, values[name])
        return idx

    def act(self, observation: Observation) -> Params:
        obs = obs_vector(observation.egocircle, observation.scan, self.observation, self._scan_scale)
        x = self.codec.inputs(obs, self.codec.current(observation.params))
        if self.xs:
            self.rewards.append(step_reward(self.distance(observation.pose)))
        eps = self.epsilon
        label = self.expert_bins(observation.pose) if self.expert is not None else None
        if self.expert_drives:
            action = label.copy()
        else:
            greedy = np.asarray(self.policy(x), dtype=np.int64)
            explore = self.rng.random(len(self.sizes)) < eps
            uniform = np.array([self.rng.integers(k) for k in self.sizes], dtype=np.int64)
            action = np.where(explore, uniform, greedy)
        self.xs.append(x)
        self.actions.append(action)
        if label is not None:
            self.labels.append(label)
        return self.codec.decode(action, observation.params)

    def transitions(
        self, outcome: str, l_min: float, travelled: float, final_pose, n_in: int
    ) -> dict:
        """The episode's transitions as arrays (obs, actions, rewards, next_obs, dones);
        `n_in` is the model input size (for an episode without decisions)."""
        n = len(self.xs)
        if n == 0:
            return {
                "obs": np.zeros((0, n_in), np.float32),
                "actions": np.zeros((0, len(self.names)), np.int64),
                "rewards": np.zeros(0, np.float32),
                "next_obs": np.zeros((0, n_in), np.float32),
                "dones": np.zeros(0, np.float32),
            }
        last = step_reward(self.distance(final_pose)) + terminal_reward(outcome, l_min, travelled)
        obs = np.stack(self.xs).astype(np.float32)
        # The last next_obs is never bootstrapped from (done = 1); it repeats x_K.
        next_obs = np.concatenate([obs[1:], obs[-1:]])
        dones = np.zeros(n, np.float32)
        dones[-1] = 1.0
        return {
            "obs": obs,
            "actions": np.stack(self.actions).astype(np.int64),
            "rewards": np.array([*self.rewards, last], dtype=np.float32),
            "next_obs": next_obs,
            "dones": dones,
        }


def rollout(
    spec_dict: dict,
    policy_state: dict,
    epsilon: float,
    seed: int,
    expert_table: dict | None = None,
    expert_drives: bool = False,
) -> dict:
    """Run one training episode; its transitions, expert labels and summary.

    `spec_dict`: `EpisodeSpec.to_dict()` of the episode (kind dqn); `epsilon`:
    the rollout's exploration rate; `seed` seeds the exploration draws.
    """
    import torch

    from navtuner_cli.experiment.episode import simulate
    from navtuner_cli.experiment.executors import limit_threads
    from navtuner_cli.policy.networks import GreedyPolicy, policy_from_state
    from navtuner_cli.tuners.oracle import BestValueCurves

    limit_threads()
    torch.set_num_threads(1)
    spec = EpisodeSpec.from_dict(spec_dict)
    codec = actions.from_meta(policy_state, "the policy snapshot")
    if expert_table is None:
        expert = None
    elif codec.kind == "members":
        expert = int(expert_table["member"])
    else:
        expert = BestValueCurves(expert_table)
    names = codec.names
    tuner = ExploringTuner(
        codec,
        GreedyPolicy(policy_from_state(policy_state)),
        epsilon,
        np.random.default_rng(np.random.SeedSequence([int(seed), 0xD9])),
        observation=spec.tuner.observation,
        expert=expert,
        expert_drives=expert_drives,
    )
    run = simulate(spec, tuner)
    r = run.result
    n_in = net_inputs(policy_state)
    trans = tuner.transitions(r.outcome, r.l_min, r.path_length, run.final_pose, n_in)
    labels = np.zeros((0, len(names)), np.int64)
    if tuner.labels:
        labels = np.stack(tuner.labels).astype(np.int64)
    ret = float(trans["rewards"].sum())
    return {
        "transitions": trans,
        "labels": labels,
        "summary": {
            "outcome": r.outcome,
            "success": int(r.outcome == "success"),
            "steps": int(len(trans["rewards"])),
            "return": ret if math.isfinite(ret) else float("nan"),
            "time": float(r.time),
            "path_length": float(r.path_length),
            "l_min": float(r.l_min),
            "wall_time": float(r.wall_time),
            "seed": int(spec.seed),
            "epsilon": float(epsilon),
        },
    }


def net_inputs(policy_state: dict) -> int:
    """Model input size (observation + parameters) of a policy snapshot."""
    import json

    cfg = json.loads(policy_state["config"])
    return int(cfg["n_obs"]) + int(cfg["n_par"])
