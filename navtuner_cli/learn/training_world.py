"""Where a DQN tuner trains: the training maze and the training episodes' limits.

The gymnasium environment and `navtuner train dqn` both train here; the held-out
greedy evaluation runs in the same world.
"""

from __future__ import annotations

import dataclasses

from navtuner_cli.spec import EpisodeSpec

# The paper's training world: maze layout 0, non-uniform obstacles at full level.
TRAIN_WORLD = ("world=maze", "world.layout=0", "obstacles=nonuniform", "obstacles.fraction=1.0")


def train_world(overrides) -> tuple[str, ...]:
    """The overrides that place a training: the paper's TRAIN_WORLD, unless `overrides`
    choose the world themselves (`world=barn`, with tuner.dqn.world_indices)."""
    own = any(str(o).lstrip("+~").split("=", 1)[0] == "world" for o in overrides)
    return () if own else TRAIN_WORLD


def rollout_world(spec: dict, index: int, world_indices) -> dict:
    """The plain spec dict of rollout `index` (0-based): its world.index drawn in turn
    from `world_indices` (empty: `spec` as it is)."""
    if not world_indices:
        return spec
    chosen = int(world_indices[int(index) % len(world_indices)])
    return {**spec, "world": {**spec["world"], "index": chosen}}


def eval_worlds(world_indices, episodes: int) -> list[int]:
    """The world indices a greedy snapshot runs once each: `episodes` of
    `world_indices` spread evenly over the list (all of them if it is shorter)."""
    w = [int(i) for i in world_indices]
    if len(w) <= episodes:
        return w
    step = len(w) / episodes
    return [w[int(k * step)] for k in range(episodes)]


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
