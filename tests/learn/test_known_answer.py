"""Known-answer problems: their answers by construction, and the default DQN
configuration solving them with the tuner's real input and action shapes."""

from __future__ import annotations

import numpy as np
import pytest
import torch

from navtuner_cli import params as P
from navtuner_cli.learn import known_answer as K


def default_tuner(preset="dqn_2d_scratch"):
    """The DQN configuration `navtuner train dqn` composes for a preset."""
    from navtuner_cli.config import compose, episode_spec

    return episode_spec(compose([f"tuner={preset}"])).tuner


def test_problem_shapes_and_answers():
    p = K.ContextualBandit("7d", seed=3)
    assert p.names == P.SPACE_7D and p.sizes.tolist() == [len(P.BINS[n]) for n in P.SPACE_7D]
    assert p.best.shape == (4, 7)
    # Every branch's best bin differs between the contexts (all branches have >= 4 bins).
    assert all(len(set(p.best[:, b])) == 4 for b in range(7))
    rng = np.random.default_rng(0)
    means = [p.observe(c, rng).mean() for c in range(4)]
    assert means == pytest.approx(list(K.LEVELS), abs=0.02)
    assert p.observe(0, rng).shape == (512,) and p.observe(0, rng).dtype == np.float32
    assert p.score(2, p.best[2]) == 1.0
    wrong = (p.best[2] + 1) % p.sizes
    assert p.score(2, wrong) == -1.0
    half = p.best[2].copy()
    half[:3] = wrong[:3]
    assert p.score(2, half) == pytest.approx((4 - 3) / 7)
    # Another seed, other answers.
    assert not np.array_equal(p.best, K.ContextualBandit("7d", seed=4).best)


class Recorder:
    """A stand-in agent: acts by a fixed rule and records what it is told."""

    def __init__(self, problem, rule):
        from navtuner_cli.spec import DQNSpec

        self.cfg = DQNSpec()
        self.problem, self.rule, self.seen = problem, rule, []
        self.names = problem.names

    def set_budget(self, n, unit="steps"):
        self.budget = n

    def epsilon(self):
        return 0.0

    def features(self, obs, bins):
        from navtuner_cli.policy.networks import build_inputs

        return build_inputs(obs, bins, self.names)

    def act(self, obs, bins, eps, rng):
        return self.rule(obs)

    def observe(self, x, action, reward, next_x, done):
        self.seen.append((np.asarray(action).copy(), reward, done, next_x[-len(self.names):].copy()))


def test_delayed_reward_pays_the_mean_score_at_the_end(monkeypatch):
    p = K.DelayedReward("2d", seed=0, horizon=4)

    def context_of(obs):
        return int(np.argmin(np.abs(np.array(K.LEVELS) - obs.mean())))

    agent = Recorder(p, lambda obs: p.best[context_of(obs)])  # always right
    monkeypatch.setattr(K, "best_bin_rate", lambda *a, **k: 0.0)
    K.run(p, agent, 12, eval_every=10**9, seed=0)
    rewards = [r for _, r, _, _ in agent.seen]
    assert [d for _, _, d, _ in agent.seen] == [False, False, False, True] * 3
    for k in range(3):
        steps, last = rewards[4 * k : 4 * k + 3], rewards[4 * k + 3]
        assert all(-1.0 <= r <= 0.0 for r in steps)  # the small action-free step penalty
        assert 999.0 <= last <= 1000.0  # every decision right: 1000 * mean score 1
    # The applied bins in the next observation are the action taken.
    for action, _, _, nxt in agent.seen:
        np.testing.assert_allclose(nxt, action / (p.sizes - 1))
    # Half the decisions wrong in one branch: the end pays 1000 * mean score.
    wrong = Recorder(p, lambda obs: np.array([(p.best[context_of(obs)][0] + 1) % 10, p.best[context_of(obs)][1]]))
    K.run(p, wrong, 4, eval_every=10**9, seed=0)
    assert -1.0 <= wrong.seen[-1][1] <= 0.0  # mean score (-1 + 1) / 2 = 0


def test_best_bin_rate_of_constant_nets():
    p = K.ContextualBandit("2d", seed=1)
    agent = K.make_agent(p, default_tuner().dqn)
    rate = K.best_bin_rate(p, agent, np.random.default_rng(0))
    assert 0.0 <= rate <= 0.5  # an untrained net picks one bin per branch for all contexts
    with torch.no_grad():
        for prm in agent.online.parameters():
            prm.zero_()
    assert K.best_bin_rate(p, agent, np.random.default_rng(0)) == pytest.approx(
        np.mean(p.best == 0)
    )  # all-zero Q: argmax is bin 0 everywhere


@pytest.mark.parametrize("space", ["2d", "7d"])
def test_default_dqn_solves_the_contextual_bandit(space):
    torch.set_num_threads(1)
    tuner = default_tuner()
    p = K.ContextualBandit(space, seed=0)
    agent = K.make_agent(p, tuner.dqn, hidden=tuner.hidden, seed=0)
    c = K.run(p, agent, 10000, eval_every=1000, seed=0)
    assert c.first_reaching(0.95) is not None, c.rate
    assert c.rate[-1] >= 0.95


@pytest.mark.slow  # 30000 decisions: about a minute on a quiet core
def test_default_dqn_solves_the_delayed_reward_problem():
    torch.set_num_threads(1)
    tuner = default_tuner()
    p = K.DelayedReward("2d", seed=0)
    agent = K.make_agent(p, tuner.dqn, hidden=tuner.hidden, seed=0)
    c = K.run(p, agent, 30000, eval_every=3000, seed=0)
    assert c.first_reaching(0.90) is not None, c.rate


def test_default_dqn_solves_a_short_delayed_reward_problem():
    """The slow test above in small: 3 decisions per episode, the reward only at the
    end of each; 10000 decisions (about 25 s). The same run with learning switched
    off stays far from the level, so reaching it is the learner's doing."""
    torch.set_num_threads(1)
    tuner = default_tuner()
    p = K.DelayedReward("2d", seed=0, horizon=3)
    agent = K.make_agent(p, tuner.dqn, hidden=tuner.hidden, seed=0)
    c = K.run(p, agent, 10000, eval_every=1000, seed=0)
    assert c.first_reaching(0.85) is not None and c.rate[-1] >= 0.85, c.rate

    frozen = K.make_agent(p, tuner.dqn, hidden=tuner.hidden, seed=0)
    frozen.observe = lambda *a, **k: None  # acts, never learns
    c = K.run(p, frozen, 2000, eval_every=1000, seed=0)
    assert max(c.rate) < 0.6, c.rate
