"""Known-answer problems for the DQN learner, with the real input and action shapes.

A learner is trusted on the navigation task only once it solves a problem whose
answer is known, fed exactly what the tuner feeds it: a 512-bin normalised
egocircle followed by the applied parameters as normalised bin indices, and an
action of one bin per branch (2 or 7 branches with the real bin counts).

Both problems draw a *context* per episode (4 of them) that is obvious from the
mean range: context k fills the egocircle with ranges around
`LEVELS[k]` (+- `noise`, clipped to [0, 1]). Each context has a best bin per
branch, drawn once from the problem's seed. A decision's *score* is the mean
over branches of +1 for the best bin and -1 for any other, so a branch's own
choice moves the reward by 2000 / branches whatever the others do, and the
reward scale is the navigation reward's (+-1000).

- `ContextualBandit` (problem a): one decision per episode, reward
  1000 * score, episode over.
- `DelayedReward` (problem b): `horizon` decisions per episode in one context;
  every step pays a small noisy penalty (like the -distance-to-path step reward,
  unrelated to the action), the last one also 1000 * the mean score of the
  episode's decisions, so the action's effect arrives only at the end, spread
  over all of them. The applied bins in the next observation are the action
  taken, as in the tuner.

`run(problem, agent, decisions, ...)` trains a `DQNAgent` through its public
acting/observing interface (the one the navigation training uses) and measures
the greedy best-bin rate every `eval_every` decisions: the share of the greedy
policy's (decision, branch) choices that are the best bin, over fresh greedy
episodes of every context (`best_bin_rate`).
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field

import numpy as np

from navtuner_cli import params as P

LEVELS = (0.2, 0.4, 0.6, 0.8)  # mean normalised range per context
N_OBS = 512  # egocircle bins


class _Problem:
    """Contexts, best bins and observations shared by both problems."""

    horizon = 1

    def __init__(self, space="2d", seed: int = 0, noise: float = 0.15, n_obs: int = N_OBS):
        # `space`: 2d or 7d (bins per parameter), or a `policy.actions` codec (e.g.
        # `Members` of a library: one branch, one action per member)
        from navtuner_cli.policy import actions

        self.actions = actions.for_space(space) if isinstance(space, str) else space
        self.space = space if isinstance(space, str) else self.actions.kind
        self.names = self.actions.names
        self.sizes = np.array(self.actions.sizes)
        self.noise, self.n_obs = float(noise), int(n_obs)
        rng = np.random.default_rng([int(seed), 7])
        # Best bins differ between contexts in every branch where the bin count allows.
        # (a branch of fewer actions than contexts repeats them)
        self.best = np.stack([np.resize(rng.permutation(k), len(LEVELS)) for k in self.sizes], axis=1)

    def observe(self, context: int, rng: np.random.Generator) -> np.ndarray:
        ranges = LEVELS[context] + self.noise * rng.standard_normal(self.n_obs)
        return np.clip(ranges, 0.0, 1.0).astype(np.float32)

    def score(self, context: int, action) -> float:
        """Mean over branches of +1 (best bin) / -1 (any other)."""
        return float(np.mean(np.where(np.asarray(action) == self.best[context], 1.0, -1.0)))

    def random_bins(self, rng: np.random.Generator) -> np.ndarray:
        return np.array([rng.integers(k) for k in self.sizes], dtype=np.int64)


class ContextualBandit(_Problem):
    """Problem (a): one decision per episode, reward 1000 * score."""

    name = "bandit"


class DelayedReward(_Problem):
    """Problem (b): `horizon` decisions, reward mostly at the end."""

    name = "delayed"

    def __init__(self, space="2d", seed=0, noise=0.15, n_obs=N_OBS, horizon=8, step_penalty=1.0):
        super().__init__(space, seed, noise, n_obs)
        self.horizon, self.step_penalty = int(horizon), float(step_penalty)


PROBLEMS = {"bandit": ContextualBandit, "delayed": DelayedReward}


def make_agent(problem: _Problem, cfg, hidden=(160, 128), seed: int = 0):
    """A `DQNAgent` with the tuner's input and action shapes for `problem`."""
    from navtuner_cli.learn.dqn import DQNAgent

    return DQNAgent("mlp", problem.n_obs, problem.actions, cfg, hidden=hidden, seed=seed)


def best_bin_rate(problem: _Problem, agent, rng: np.random.Generator, per_context: int = 50) -> float:
    """Greedy best-bin rate: the share of greedy (decision, branch) choices that
    are the context's best bin, over `per_context` fresh greedy episodes of every
    context. An episode starts from random applied bins; in the delayed problem
    each later decision sees the bins the greedy policy applied before, as a
    greedy tuner would."""
    from navtuner_cli.policy.networks import greedy_batch

    contexts = np.repeat(np.arange(len(LEVELS)), per_context)
    bins = np.stack([problem.random_bins(rng) for _ in contexts])
    hits = []
    for _ in range(problem.horizon):
        obs = np.stack([problem.observe(int(c), rng) for c in contexts])
        greedy = greedy_batch(agent.online, agent.features(obs, bins))
        hits.append(greedy == problem.best[contexts])
        bins = greedy
    return float(np.mean(hits))


@dataclass
class Curve:
    problem: str
    space: str
    decisions: list[int] = field(default_factory=list)
    rate: list[float] = field(default_factory=list)
    wall_s: float = 0.0

    def first_reaching(self, level: float) -> int | None:
        """The first evaluated decision count at which the rate reached `level`
        and stayed there at every later evaluation."""
        hit = None
        for d, r in zip(self.decisions, self.rate, strict=True):
            if r >= level:
                hit = d if hit is None else hit
            else:
                hit = None
        return hit


def run(problem: _Problem, agent, decisions: int, eval_every: int = 1000, seed: int = 0) -> Curve:
    """Train `agent` for `decisions` decisions on `problem`; the greedy curve.

    The decisions are the budget: epsilon decays over the agent config's
    `eps_fraction` of them, as a navigation training's does over its rollouts.
    """
    rng = np.random.default_rng([int(seed), 1])
    eval_rng_seed = [int(seed), 2]
    agent.set_budget(decisions, "steps")
    curve = Curve(problem.name, problem.space)
    t0 = time.perf_counter()
    done_decisions = 0
    while done_decisions < decisions:
        context = int(rng.integers(len(LEVELS)))
        bins = problem.random_bins(rng)
        obs = problem.observe(context, rng)
        x = agent.features(obs, bins)
        scores = []
        for t in range(problem.horizon):
            action = agent.act(obs, bins, agent.epsilon(), rng)
            scores.append(problem.score(context, action))
            last = t == problem.horizon - 1 or done_decisions + 1 >= decisions
            if problem.horizon == 1:
                reward = 1000.0 * scores[-1]
            else:
                reward = -getattr(problem, "step_penalty", 0.0) * float(rng.random())
                if last:
                    reward += 1000.0 * float(np.mean(scores))
            bins, obs = action, problem.observe(context, rng)
            next_x = agent.features(obs, bins)
            agent.observe(x, action, reward, next_x, last)
            x = next_x
            done_decisions += 1
            if done_decisions % eval_every == 0:
                curve.decisions.append(done_decisions)
                curve.rate.append(best_bin_rate(problem, agent, np.random.default_rng(eval_rng_seed)))
            if last:
                break
    curve.wall_s = time.perf_counter() - t0
    return curve


def member_library(k: int) -> dict:
    """A library table of `k` distinct members (DV with d_LA at its first `k` bins),
    for the known-answer problems of a DQN over library members."""
    names = P.NAMES
    members = []
    for j in range(int(k)):
        params = {n: getattr(P.DEFAULTS, n) for n in names}
        params["max_depth"] = P.BINS["max_depth"][j]
        members.append({"name": f"member_{j}", "params": params, "sr": 0.0, "adds": 0,
                        "coverage": 0.0})  # fmt: skip
    return {"format": "navtuner-library/1", "k": int(k), "members": members}


# ------------------------------------------------------------------ choosing a member


def member_choice(
    n: int, k: int = 4, seed: int = 0, noise: float = 0.15, p_right: float = 0.95,
    p_other: float = 0.3, p_member0: float = 0.6, n_obs: int = N_OBS,
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:  # fmt: skip
    """The chooser's known-answer problem, with the real input shape (a 512-bin
    egocircle) and outcomes of K library members: (x (n, n_obs), y (n, K) bool,
    right (n,) the member made for each problem).

    Each problem draws a context j in 0..K-1, visible in the egocircle: the j-th of K
    equal sectors is open (range 1) and the rest read about 0.3 (+- `noise`). The
    member made for it succeeds with probability `p_right`, member 0 elsewhere with
    `p_member0` (so it is the best single member, as in a library) and the others
    with `p_other`: noisy labels, as navigation outcomes are. A chooser that reads
    the sector reaches about `p_right`; member 0 alone about
    (p_right + (K - 1) p_member0) / K."""
    rng = np.random.default_rng([int(seed), 13])
    right = rng.integers(0, k, size=n)
    x = np.clip(0.3 + noise * rng.standard_normal((n, n_obs)), 0.0, 1.0)
    sector = np.arange(n_obs) * k // n_obs
    x[sector[None, :] == right[:, None]] = 1.0
    p = np.full((n, k), p_other)
    p[:, 0] = p_member0
    p[np.arange(n), right] = p_right
    y = rng.random((n, k)) < p
    return x.astype(np.float32), y, right
