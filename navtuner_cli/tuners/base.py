"""The tuner protocol: what the episode loop asks of every tuner.

`reset(context)` is called once at episode start and returns the initial
parameters; `act(observation)` is called every `episode.tuner_period` seconds of
sim time (first call at one period) and returns the parameters to apply.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Protocol, runtime_checkable

import numpy as np

from navtuner_cli.params import Params
from navtuner_cli.spec import EpisodeSpec
from navtuner_cli.worlds.base import World

# Egocircle observations are normalised by the largest look-ahead bin, so the
# tuner sees the same scale whatever d_LA is currently applied.
OBS_RANGE = 5.5  # [m]


@dataclass
class TunerContext:
    spec: EpisodeSpec
    world: World
    params: Params  # the planner's configured parameters (DV unless overridden)
    rng: np.random.Generator
    reference: np.ndarray = field(default_factory=lambda: np.empty((0, 2)))  # true-map optimal path
    l_min: float = float("nan")  # its length [m]


@dataclass
class Observation:
    t: float  # sim time [s]
    pose: np.ndarray  # x, y [m], yaw [rad] (ground truth)
    egocircle: np.ndarray  # (512,) min range per bin / OBS_RANGE, in [0, 1]
    scan: np.ndarray  # (rays,) raw depth scan [m]
    params: Params  # the parameters currently applied
    extra: dict = field(default_factory=dict)


@runtime_checkable
class Tuner(Protocol):
    name: str

    def reset(self, context: TunerContext) -> Params: ...

    def act(self, observation: Observation) -> Params: ...
