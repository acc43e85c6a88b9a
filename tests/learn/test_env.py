"""The gymnasium environment: env_checker, gymnasium.make, rewards and episode ends."""

import gymnasium
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

from navtuner_cli import params as P
from navtuner_cli.learn.env import NavTunerEnv

SHORT = ["tuner.dqn.episode_timeout=5"]  # decisions at 2 s and 4 s, timeout at 5 s


@pytest.mark.filterwarnings("error")  # every complaint of the checker fails the test
def test_check_env_passes_with_its_warnings_as_errors():
    env = NavTunerEnv(SHORT)
    try:
        check_env(env, skip_render_check=True)
    finally:
        env.close()


@pytest.mark.filterwarnings("error")
def test_observations_are_in_the_space_and_reset_follows_the_seed():
    env = NavTunerEnv(SHORT)
    try:
        space = env.observation_space
        assert space.shape == (512,) and space.dtype == np.float32
        a, info = env.reset(seed=7)
        assert a.shape == (512,) and a.dtype == np.float32 and space.contains(a)
        assert info["seed"] == 7 and info["outcome"] is None
        assert env.action_space.contains(env.action_space.sample())
        obs, reward, term, trunc, info = env.step(np.array([2, 4]))
        assert obs.shape == (512,) and obs.dtype == np.float32 and space.contains(obs)
        assert isinstance(reward, float) and isinstance(term, bool) and isinstance(trunc, bool)
        assert info["t"] == pytest.approx(4.0, abs=1e-6)  # the next decision, one period on
        # The egocircle saw something: not all free space, not all blocked.
        assert 0.0 < float(a.min()) < 1.0 and a.max() == 1.0

        b, info_b = env.reset(seed=7)
        np.testing.assert_array_equal(a, b)
        np.testing.assert_array_equal(info["pose"], env.step(np.array([2, 4]))[4]["pose"])
        c, info_c = env.reset(seed=8)
        assert space.contains(c) and info_c["seed"] == 8
        assert not np.array_equal(a, c)  # another seed, another world
    finally:
        env.close()


def test_gymnasium_make_builds_the_7d_env_and_steps_to_the_end():
    env = gymnasium.make("navtuner_cli.learn.env:NavTuner-v0", overrides=["tuner=dqn_7d", *SHORT])
    try:
        assert list(env.action_space.nvec) == [len(P.BINS[n]) for n in P.SPACE_7D]
        obs, info = env.reset(seed=4)
        assert obs.shape == (512,) and obs.dtype == np.float32 and info["outcome"] is None
        assert info["t"] == pytest.approx(2.0, abs=1e-6)
        action = np.array([9, 0, 0, 0, 0, 0, 0])
        rewards, ends = [], []
        while True:
            obs, r, term, trunc, info = env.step(action)
            rewards.append(r)
            ends.append((term, trunc))
            if term or trunc:
                break
        assert info["params"]["max_depth"] == 5.5 and info["params"]["planner_frequency"] == 1 / 16
        # Per decision: minus a distance; at the end a +-1000 terminal term on top.
        assert all(-25.0 < r <= 0.0 for r in rewards[:-1])
        if info["outcome"] == "success":
            assert ends[-1] == (True, False) and rewards[-1] > 0
        else:
            assert rewards[-1] < -999.0
            assert ends[-1] == ((True, False) if info["outcome"] == "collision" else (False, True))
        with pytest.raises(RuntimeError):
            env.step(action)
    finally:
        env.close()


def test_same_seed_same_episode():
    env = NavTunerEnv(SHORT)
    try:
        a, _ = env.reset(seed=7)
        ra = env.step(np.array([2, 4]))[1]
        b, _ = env.reset(seed=7)
        rb = env.step(np.array([2, 4]))[1]
        np.testing.assert_array_equal(a, b)
        assert ra == rb
        with pytest.raises(ValueError, match="outside"):
            env.step(np.array([10, 0]))
    finally:
        env.close()
