"""Where a DQN tuner trains: the training maze and the training episodes' limits.

The gymnasium environment and `navtuner train dqn` both train here; the held-out
greedy evaluation runs in the same world.
"""

from __future__ import annotations

import dataclasses

from navtuner_cli.spec import EpisodeSpec

# The paper's training world: maze layout 0, non-uniform obstacles at full level.
TRAIN_WORLD = ("world=maze", "world.layout=0", "obstacles=nonuniform", "obstacles.fraction=1.0")


def training_episode(spec: EpisodeSpec, record_trace: bool | None = None) -> EpisodeSpec:
    """`spec` with the episode limits of its DQN tuner's training (tuner.dqn.episode_timeout,
    tuner.dqn.no_progress_timeout); `record_trace` also set when given."""
    d = spec.tuner.dqn
    changes = {
        "timeout": float(d.episode_timeout),
        "no_progress_timeout": float(d.no_progress_timeout),
    }
    if record_trace is not None:
        changes["record_trace"] = bool(record_trace)
    return dataclasses.replace(spec, episode=dataclasses.replace(spec.episode, **changes))
