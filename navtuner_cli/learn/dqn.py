"""Branching Double-DQN: reward, replay buffer, epsilon schedule, agent, greedy policy.

The agent learns one Q function per tuned parameter (branch) on a shared
trunk (`models.BranchingQNet`). An action is one bin index per branch.

TD target, per branch b (Double DQN: the online net picks, the target net
evaluates):

    y_b = R + gamma^m * (1 - done) * Q_target_b(s', argmax_a Q_online_b(s', a))

with R the discounted sum of the next m <= n_step rewards and s' the state m
decisions later (m < n_step only where the episode ended first); n_step = 1 is
the one-step target.

loss = mean over branches of Huber(Q_b(s, a_b), y_b).

Each branch keeps its own target ("independent" targets in Tavakoli et al.,
"Action Branching Architectures for Deep Reinforcement Learning", 2018) rather
than one target averaged over branches: the branches here are different planner
parameters whose next-state values need not agree, and averaging would let a
badly estimated branch pull every other branch's target.

`step_reward` / `terminal_reward` are the RL reward of REFERENCE section 6.
Rewards are multiplied by `reward_scale` inside the target only (the buffer
keeps raw rewards for logging); with terminal rewards of +-1000 this keeps Q
values near unit scale, where the Huber loss and gradient clipping behave.

For parallel rollouts, `policy_state()` is a plain dict of numpy arrays that an
actor process turns into a CPU network with `policy.networks.policy_from_state`; actors send
transitions back and the learner stores them with `ReplayBuffer.extend`.
"""

from __future__ import annotations

import copy
import dataclasses
import json
import math

import numpy as np
import torch
from torch import nn

from navtuner_cli.errors import NavTunerError
from navtuner_cli.policy import actions, checkpoint
from navtuner_cli.policy.networks import (
    BranchingQNet,
    build_net,
    greedy_actions,
    model_meta,
    net_config,
    seeded,
)
from navtuner_cli.spec import DQNSpec

# ------------------------------------------------------------------ reward
# REFERENCE section 6. The paper writes the success bonus with l / l_min, which
# would pay for detours; the authors' code (and SPL) use l_min / l, as here,
# with l floored at l_min (as SPL does) so a path a little shorter than the
# grid reference cannot earn more than the full bonus.

SUCCESS_REWARD = 1000.0
FAILURE_REWARD = -1000.0


def step_reward(distance_to_reference: float) -> float:
    """Reward of one tuner period: minus the robot's distance [m] to the
    nearest point of the reference path."""
    return -float(distance_to_reference)


def terminal_reward(outcome: str, reference_length: float, travelled: float) -> float:
    """+1000 * l_min / max(l, l_min) on success; -1000 on any failure
    (collision, timeout, stuck)."""
    if outcome != "success":
        return FAILURE_REWARD
    l_min = float(reference_length)
    if l_min <= 0.0:
        return SUCCESS_REWARD
    return SUCCESS_REWARD * l_min / max(float(travelled), l_min)


class ReplayBuffer:
    """Fixed-capacity ring buffer of transitions (numpy), sampled with its own
    seeded generator."""

    def __init__(self, capacity: int, n_in: int, n_branches: int, seed: int = 0):
        if capacity <= 0:
            raise NavTunerError(f"replay buffer size must be positive, got {capacity}")
        self.capacity, self.n_in, self.n_branches = int(capacity), int(n_in), int(n_branches)
        self.obs = np.zeros((self.capacity, self.n_in), dtype=np.float32)
        self.next_obs = np.zeros((self.capacity, self.n_in), dtype=np.float32)
        self.actions = np.zeros((self.capacity, self.n_branches), dtype=np.int64)
        self.rewards = np.zeros(self.capacity, dtype=np.float32)
        self.dones = np.zeros(self.capacity, dtype=np.float32)
        # gamma^m (1 - done) of each stored m-step transition
        self.discounts = np.zeros(self.capacity, dtype=np.float32)
        self.pos = 0  # next slot to write
        self.size = 0
        self.rng = np.random.default_rng(seed)

    def __len__(self) -> int:
        return self.size

    def add(self, obs, action, reward: float, next_obs, done: bool, discount: float = 0.0) -> None:
        """Store one transition; `discount` is gamma^m for an m-step transition
        (ignored when `done`)."""
        i = self.pos
        self.obs[i] = obs
        self.next_obs[i] = next_obs
        self.actions[i] = action
        self.rewards[i] = reward
        self.dones[i] = float(done)
        self.discounts[i] = 0.0 if done else float(discount)
        self.pos = (i + 1) % self.capacity
        self.size = min(self.size + 1, self.capacity)

    def extend(self, batch: dict) -> None:
        """Add transitions given as arrays (keys obs, actions, rewards, next_obs,
        dones, discounts)."""
        n = len(batch["rewards"])
        for j in range(n):
            self.add(
                batch["obs"][j],
                batch["actions"][j],
                batch["rewards"][j],
                batch["next_obs"][j],
                batch["dones"][j],
                batch["discounts"][j],
            )

    def sample(self, batch_size: int) -> dict:
        if self.size == 0:
            raise ValueError("cannot sample from an empty replay buffer")
        idx = self.rng.integers(0, self.size, size=int(batch_size))
        return {
            "obs": self.obs[idx],
            "actions": self.actions[idx],
            "rewards": self.rewards[idx],
            "next_obs": self.next_obs[idx],
            "dones": self.dones[idx],
            "discounts": self.discounts[idx],
        }

    def state_dict(self) -> dict:
        n = self.size
        return {
            "obs": self.obs[:n].copy(),
            "next_obs": self.next_obs[:n].copy(),
            "actions": self.actions[:n].copy(),
            "rewards": self.rewards[:n].copy(),
            "dones": self.dones[:n].copy(),
            "discounts": self.discounts[:n].copy(),
            "pos": int(self.pos),
            "capacity": int(self.capacity),
            # 128-bit generator state as JSON text: plain data for weights_only loading.
            "rng": json.dumps(self.rng.bit_generator.state),
        }

    def load_state_dict(self, state: dict) -> None:
        if int(state["capacity"]) != self.capacity:
            raise NavTunerError(
                f"checkpoint replay buffer holds {int(state['capacity'])} transitions, "
                f"the config asks for {self.capacity}"
            )
        n = len(np.asarray(state["rewards"]))
        for name in ("obs", "next_obs", "actions", "rewards", "dones", "discounts"):
            getattr(self, name)[:n] = np.asarray(state[name])
        self.size, self.pos = n, int(state["pos"])
        self.rng.bit_generator.state = json.loads(state["rng"])


class EpsilonSchedule:
    """Exploration rate as a function of progress through a training budget
    (tuner decisions, or rollouts in `navtuner train dqn`).

    linear: start -> end in `steps` steps, then constant; exponential: geometric
    interpolation start * (end / start) ** (step / steps), reaching `end` at
    `steps`. It decays with progress, greedy steps or not.
    """

    def __init__(self, start: float, end: float, steps: int, kind: str = "linear"):
        if not (0.0 <= end <= start <= 1.0):
            raise NavTunerError(f"epsilon must decay within [0, 1]: start={start}, end={end}")
        if kind not in ("linear", "exponential"):
            raise NavTunerError(f"unknown epsilon schedule {kind!r}; use linear or exponential")
        if kind == "exponential" and end <= 0.0:
            raise NavTunerError("an exponential epsilon schedule needs eps_end > 0")
        self.start, self.end, self.steps, self.kind = float(start), float(end), int(steps), kind

    def value(self, step: int) -> float:
        frac = 1.0 if self.steps <= 0 else min(max(step, 0) / self.steps, 1.0)
        if self.kind == "linear":
            return self.start + (self.end - self.start) * frac
        if self.start == 0.0:
            return 0.0
        return self.start * math.exp(frac * math.log(self.end / self.start))


def adam(parameters, lr: float) -> torch.optim.Adam:
    """Adam with the fused CPU kernel where this torch has it: the same update
    rule as the per-tensor loop, about 3x faster on the learner's ~20 tensors."""
    parameters = list(parameters)
    try:
        return torch.optim.Adam(parameters, lr=lr, fused=True)
    except (RuntimeError, TypeError, ValueError):
        return torch.optim.Adam(parameters, lr=lr)


class DQNAgent:
    """Learner side of branching Double-DQN; `names` are the tuned parameters (one
    branch of bins each) or a `policy.actions` codec (e.g. library members)."""

    def __init__(
        self,
        arch: str,
        n_obs: int,
        names,
        cfg: DQNSpec,
        hidden=(256, 128),
        circular: bool = True,
        seed: int = 0,
        budget: int = 0,
        budget_unit: str = "steps",
    ):
        # what the branches' actions mean (bins of parameters, or library members);
        # unknown parameter names fail here, before building nets
        self.actions = actions.of(names)
        self.names = self.actions.names
        self.cfg = cfg
        branches = list(self.actions.sizes)
        self.net_cfg = net_config(arch, n_obs, len(self.names), branches, hidden, circular)
        with seeded(seed):
            self.online = build_net(BranchingQNet, self.net_cfg)
        self.target = copy.deepcopy(self.online)
        for p in self.target.parameters():
            p.requires_grad_(False)
        self.optimizer = adam(self.online.parameters(), float(cfg.lr))
        self.buffer = ReplayBuffer(cfg.buffer_size, n_obs + len(self.names), len(branches), seed)
        if int(cfg.n_step) < 1:
            raise NavTunerError(f"tuner.dqn.n_step must be >= 1, got {cfg.n_step}")
        self._pending: list[tuple] = []  # the current episode's last n_step - 1 transitions
        self.set_budget(budget, budget_unit)
        self.env_steps = 0  # transitions observed
        self.updates = 0  # gradient steps taken
        self.rollouts = 0  # episodes finished (set by the training loop)

    def set_budget(self, budget: int, unit: str = "steps") -> None:
        """Epsilon decays over `eps_fraction` of `budget` units: environment
        steps ("steps") or finished episodes ("rollouts")."""
        if unit not in ("steps", "rollouts"):
            raise ValueError(f"unknown budget unit {unit!r}")
        frac = float(self.cfg.eps_fraction)
        if not 0.0 <= frac <= 1.0:
            raise NavTunerError(f"tuner.dqn.eps_fraction must be within [0, 1], got {frac}")
        cfg = self.cfg
        self.budget_unit = unit
        self.schedule = EpsilonSchedule(
            cfg.eps_start, cfg.eps_end, round(frac * max(int(budget), 0)), cfg.eps_schedule
        )

    # ------------------------------------------------------------ acting

    @property
    def n_in(self) -> int:
        return self.net_cfg["n_obs"] + self.net_cfg["n_par"]

    def features(self, obs, params_idx) -> np.ndarray:
        return self.actions.inputs(obs, params_idx)

    def epsilon(self, at: int | None = None) -> float:
        """Exploration rate after `at` budget units (default: those used so far)."""
        if at is None:
            at = self.env_steps if self.budget_unit == "steps" else self.rollouts
        return self.schedule.value(at)

    def act(self, obs, params_idx, epsilon: float, rng: np.random.Generator) -> np.ndarray:
        """Per-branch epsilon-greedy bin indices: each branch explores on its own."""
        greedy = greedy_actions(self.online, self.features(obs, params_idx))
        sizes = self.net_cfg["heads"]
        explore = rng.random(len(sizes)) < epsilon
        uniform = np.array([rng.integers(k) for k in sizes], dtype=np.int64)
        return np.where(explore, uniform, greedy)

    # ------------------------------------------------------------ learning

    def store(self, x, action, reward: float, next_x, done: bool) -> None:
        """Record one environment step (inputs built with `features`), in episode
        order. The buffer receives n_step-step transitions: the one starting
        n_step - 1 steps ago once this step completes it, and at the episode's
        end every one still open, each cut at the end."""
        n, gamma = int(self.cfg.n_step), float(self.cfg.gamma)
        self._pending.append((x, action, float(reward)))
        self.env_steps += 1
        while self._pending and (done or len(self._pending) >= n):
            ret = 0.0
            for k, (_, _, r) in enumerate(self._pending):
                ret += gamma**k * r
            x0, a0, _ = self._pending.pop(0)
            self.buffer.add(x0, a0, ret, next_x, done, gamma ** (len(self._pending) + 1))
            if not done:
                break

    def train_due(self) -> bool:
        cfg = self.cfg
        return len(self.buffer) >= max(cfg.learning_starts, 1) and self.env_steps % cfg.train_every == 0

    def observe(self, x, action, reward: float, next_x, done: bool) -> dict | None:
        """`store` one step and take a gradient step when one is due.

        Returns the update metrics when a gradient step was taken, else None.
        """
        self.store(x, action, reward, next_x, done)
        if not self.train_due():
            return None
        return self.update(self.buffer.sample(self.cfg.batch_size))

    def _tensors(self, batch: dict):
        if "discounts" in batch:
            disc = torch.as_tensor(batch["discounts"], dtype=torch.float32)
        else:  # one-step transitions given by hand
            disc = self.cfg.gamma * (1.0 - torch.as_tensor(batch["dones"], dtype=torch.float32))
        return (
            torch.as_tensor(batch["obs"], dtype=torch.float32),
            torch.as_tensor(batch["actions"], dtype=torch.int64),
            torch.as_tensor(batch["rewards"], dtype=torch.float32),
            torch.as_tensor(batch["next_obs"], dtype=torch.float32),
            disc,
        )

    def td_targets(self, batch: dict) -> torch.Tensor:
        """Double-DQN targets, (B, branches), without gradient."""
        _, _, r, s2, disc = self._tensors(batch)
        r = r * float(self.cfg.reward_scale)
        with torch.no_grad():
            q_online = self.online(s2)
            q_target = self.target(s2)
            ys = []
            for qo, qt in zip(q_online, q_target, strict=True):
                a_star = qo.argmax(dim=1, keepdim=True)
                ys.append(r + disc * qt.gather(1, a_star).squeeze(1))
        return torch.stack(ys, dim=1)

    def loss(self, batch: dict) -> tuple[torch.Tensor, torch.Tensor]:
        """(loss, Q(s, a) per branch (B, branches)) on `batch`."""
        s, a, *_ = self._tensors(batch)
        y = self.td_targets(batch)
        qs = self.online(s)
        q_sa = torch.stack([q.gather(1, a[:, [b]]).squeeze(1) for b, q in enumerate(qs)], dim=1)
        huber = nn.functional.huber_loss(q_sa, y, reduction="none", delta=self.cfg.huber_delta)
        return huber.mean(dim=0).mean(), q_sa

    def update(self, batch: dict) -> dict:
        """One gradient step on `batch`; syncs the target net every `target_sync` steps."""
        self.online.train()
        loss, q_sa = self.loss(batch)
        self.optimizer.zero_grad(set_to_none=True)
        loss.backward()
        grad_norm = nn.utils.clip_grad_norm_(self.online.parameters(), self.cfg.grad_clip)
        self.optimizer.step()
        self.updates += 1
        if self.updates % max(int(self.cfg.target_sync), 1) == 0:
            self.sync_target()
        return {
            "losses/td_loss": float(loss.detach()),
            "losses/q_values": float(q_sa.detach().mean()),
            "losses/grad_norm": float(grad_norm),
            "charts/epsilon": self.epsilon(),
            "charts/updates": self.updates,
        }

    def imitation_update(self, x, expert_idx, margin: float = 0.8) -> dict:
        """Warm start: one step of the large-margin loss of Hester et al. (DQfD),
        max_a [Q_b(s, a) + margin * (a != a*_b)] - Q_b(s, a*_b), per branch.

        It makes the expert bins (the best values) greedy while leaving Q on the
        scale of returns, so TD learning can take over afterwards.
        """
        self.online.train()
        s = torch.as_tensor(np.asarray(x), dtype=torch.float32)
        a = torch.as_tensor(np.asarray(expert_idx), dtype=torch.int64)
        qs = self.online(s)
        losses = []
        for b, q in enumerate(qs):
            bonus = torch.full_like(q, float(margin))
            bonus.scatter_(1, a[:, [b]], 0.0)
            q_expert = q.gather(1, a[:, [b]]).squeeze(1)
            losses.append(((q + bonus).max(dim=1).values - q_expert).mean())
        loss = torch.stack(losses).mean()
        self.optimizer.zero_grad(set_to_none=True)
        loss.backward()
        nn.utils.clip_grad_norm_(self.online.parameters(), self.cfg.grad_clip)
        self.optimizer.step()
        self.updates += 1
        if self.updates % max(int(self.cfg.target_sync), 1) == 0:
            self.sync_target()
        return {"losses/imitation": float(loss.detach()), "charts/updates": self.updates}

    def sync_target(self) -> None:
        self.target.load_state_dict(self.online.state_dict())

    # ------------------------------------------------------------ state

    def policy_state(self) -> dict:
        """Greedy-policy snapshot as plain data (numpy arrays + JSON config text)."""
        return {
            "config": json.dumps(self.net_cfg),
            "weights": {
                k: v.detach().cpu().numpy().copy() for k, v in self.online.state_dict().items()
            },
            "names": list(self.names),
            **self.actions.extra_meta(),
        }

    def state_dict(self, include_buffer: bool = True) -> dict:
        state = {
            "online": self.online.state_dict(),
            "target": self.target.state_dict(),
            "optimizer": self.optimizer.state_dict(),
            "counters": {
                "env_steps": self.env_steps,
                "updates": self.updates,
                "rollouts": self.rollouts,
            },
        }
        if include_buffer:
            state["buffer"] = self.buffer.state_dict()
        return state

    def load_state_dict(self, state: dict) -> None:
        self.online.load_state_dict(state["online"])
        self.target.load_state_dict(state["target"])
        self.optimizer.load_state_dict(state["optimizer"])
        c = state["counters"]
        self.env_steps, self.updates, self.rollouts = (
            int(c["env_steps"]),
            int(c["updates"]),
            int(c["rollouts"]),
        )
        if "buffer" in state:
            self.buffer.load_state_dict(state["buffer"])

    def metadata(self, space: str, observation: str, **extra) -> dict:
        """Checkpoint metadata; `extra` (e.g. the whole run's config_hash) wins
        over the defaults computed here."""
        cfg = dataclasses.asdict(self.cfg)
        meta = model_meta(
            "dqn",
            space,
            observation,
            self.names,
            self.net_cfg,
            rollouts=self.rollouts,
            env_steps=self.env_steps,
            updates=self.updates,
            epsilon=self.epsilon(),
            dqn=cfg,
            config_hash=checkpoint.config_hash({"dqn": cfg, "net": self.net_cfg}),
            **self.actions.extra_meta(),
        )
        meta.update(extra)
        return meta

    def save(self, path, space: str, observation: str, include_buffer=True, **meta):
        """Checkpoint with everything needed to resume (or, without the buffer,
        to evaluate); `meta` adds e.g. config_hash."""
        return checkpoint.save(
            path, self.state_dict(include_buffer), self.metadata(space, observation, **meta)
        )

    @classmethod
    def load(cls, path, cfg: DQNSpec, seed: int = 0, expect: dict | None = None) -> DQNAgent:
        """Resume an agent from a checkpoint written by `save`."""
        state, meta = checkpoint.load(path, {"kind": "dqn", **(expect or {})})
        net = meta["net"]
        agent = cls(
            net["arch"],
            net["n_obs"],
            actions.from_meta(meta, str(path)),
            cfg,
            hidden=net["hidden"],
            circular=net["circular"],
            seed=seed,
        )
        try:
            agent.load_state_dict(state)
        except (KeyError, RuntimeError, ValueError) as exc:
            first = str(exc).strip().splitlines()[0] if str(exc).strip() else type(exc).__name__
            raise NavTunerError(
                f"checkpoint {path} does not fit its own metadata: {first}"
            ) from None
        return agent
