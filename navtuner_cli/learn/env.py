"""NavTuner as a gymnasium environment, for other RL libraries.

One step = one tuner decision: the action (a bin index per tuned parameter,
`MultiDiscrete` over the bins of the space `tuner.space`) is applied and the
episode runs one tuner period (2 s) on, to the next decision or to its end.
The observation is the egocircle (512 min ranges / 5.5 m, float32 in [0, 1]).

Reward (REFERENCE section 6, as in `navtuner train dqn`): minus the distance [m]
from the robot to the true-map reference path at the next decision; when the
episode ends, that distance at the final pose plus +1000 l_min / l on success
or -1000 on failure. `terminated` on success or collision; `truncated` on
timeout or stuck (no progress for `episode.no_progress_timeout`), which are
cut-offs by time. `info` holds the outcome, sim time, pose and the applied
parameters.

The episode is built from Hydra overrides (or an `EpisodeSpec`); without a
seed, `reset` draws the episode seed from the environment's generator. The
defaults are the training episodes of `navtuner train dqn`.

Importing this module registers the id NavTuner-v0 with gymnasium, so
gymnasium's module-qualified id builds it from any script, with no import of
ours first: `gymnasium.make("navtuner_cli.learn.env:NavTuner-v0", overrides=[...])`.
gymnasium is the `gym` extra (`pip install "navtuner[gym]"`).
"""

from __future__ import annotations

import dataclasses

try:
    import gymnasium as gym
    from gymnasium import spaces
except ImportError as exc:  # the optional extra
    raise ImportError(
        'the NavTuner gymnasium environment needs gymnasium: pip install "navtuner[gym]"'
    ) from exc
import numpy as np

from navtuner_cli import params as P
from navtuner_cli.experiment.episode import EpisodeLoop, episode_world
from navtuner_cli.learn.dqn import step_reward, terminal_reward
from navtuner_cli.nav.reference import distance_to_path
from navtuner_cli.params import planner_params
from navtuner_cli.spec import EpisodeSpec

ENV_ID = "NavTuner-v0"
MAKE_ID = f"navtuner_cli.learn.env:{ENV_ID}"  # what gymnasium.make takes, from anywhere


class NavTunerEnv(gym.Env):
    metadata = {"render_modes": []}

    def __init__(self, overrides=(), spec: EpisodeSpec | None = None):
        if spec is None:
            from navtuner_cli.config import load_spec
            from navtuner_cli.learn.training_world import TRAIN_WORLD, training_episode

            spec = load_spec(["tuner=dqn", *TRAIN_WORLD, *list(overrides)])
            if not any(o.startswith("episode.") for o in overrides):
                spec = training_episode(spec)
        self.spec_base = dataclasses.replace(
            spec, episode=dataclasses.replace(spec.episode, record_trace=False)
        )
        self.names = P.space(spec.tuner.space)
        self.action_space = spaces.MultiDiscrete([len(P.BINS[n]) for n in self.names])
        n = int(spec.planner.egocircle_bins)
        self.observation_space = spaces.Box(0.0, 1.0, shape=(n,), dtype=np.float32)
        self._loop: EpisodeLoop | None = None
        self._obs = None
        self._ended = False

    def reset(self, *, seed: int | None = None, options: dict | None = None):
        super().reset(seed=seed)
        self._close_loop()
        ep_seed = int(seed) if seed is not None else int(self.np_random.integers(2**31))
        spec = dataclasses.replace(self.spec_base, seed=ep_seed)
        self.episode_spec = spec
        setup = episode_world(spec)
        world, self.reference, self.l_min = setup.world, setup.ref_path, setup.l_min
        self.goal = np.asarray(world.goal, dtype=float)
        self._loop = EpisodeLoop(spec, world, planner_params(spec.planner))
        self._obs = self._loop.next_decision()
        self._ended = False
        return self._observation(), self._info()

    def step(self, action):
        loop = self._loop
        if loop is None:
            raise RuntimeError("call reset() before step()")
        if self._ended:
            raise RuntimeError("the episode has ended; call reset()")
        action = np.asarray(action, dtype=np.int64).reshape(-1)
        if not self.action_space.contains(action):
            raise ValueError(f"action {action.tolist()} is outside {self.action_space}")
        # An episode that ended before its first decision ends at this step.
        if self._obs is not None:
            loop.apply(P.decode(action, self.names, base=self._obs.params), self._obs)
            self._obs = loop.next_decision()
        reward = step_reward(self._distance(loop.pose))
        terminated = truncated = False
        if loop.done:
            self._ended = True
            reward += terminal_reward(loop.outcome, self.l_min, loop.length)
            terminated = loop.outcome in ("success", "collision")
            truncated = not terminated
        return self._observation(), float(reward), terminated, truncated, self._info()

    def _distance(self, pose) -> float:
        if self.reference.shape[0] == 0:
            return float(np.hypot(*(np.asarray(pose[:2]) - self.goal)))
        return float(distance_to_path(np.asarray(pose[:2]), self.reference)[0])

    def _observation(self) -> np.ndarray:
        # An episode that ended before a decision shows the last egocircle.
        obs = self._loop.nav.egocircle.observation()
        return np.clip(np.asarray(obs, dtype=np.float32), 0.0, 1.0)

    def _info(self) -> dict:
        loop = self._loop
        params = self._obs.params if self._obs is not None else loop.nav.params
        return {
            "outcome": loop.outcome if loop.done else None,
            "t": loop.time,
            "pose": loop.pose,
            "params": params.as_dict(),
            "seed": int(self.episode_spec.seed),
            "l_min": float(self.l_min),
            "path_length": float(loop.length),
        }

    def _close_loop(self) -> None:
        if self._loop is not None:
            self._loop.close()
            self._loop = None

    def close(self) -> None:
        self._close_loop()
        super().close()


if ENV_ID not in gym.registry:
    gym.register(id=ENV_ID, entry_point=f"{__name__}:NavTunerEnv")
