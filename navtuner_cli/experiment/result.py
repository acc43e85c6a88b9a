"""`EpisodeResult`: what one episode returns and the ledger stores."""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field

OUTCOMES = ("success", "collision", "timeout", "stuck", "error")


@dataclass
class EpisodeResult:
    outcome: str  # one of OUTCOMES
    path_length: float  # driven length [m]
    time: float  # sim time at the end [s]
    l_min: float  # reference (optimal, true map) path length [m]; nan if none
    spl: float  # success weighted by path length: l_min / max(l, l_min) on success, else 0
    replans: int  # global plans computed
    wall_time: float  # [s]
    world: str
    seed: int
    tuner: str
    start: list[float]  # x, y, yaw
    goal: list[float]  # x, y
    obstacles_requested: int
    obstacles_placed: int
    # BARN difficulty metrics of the world along the reference path
    # (navtuner_cli.worlds.difficulty.METRICS); empty in results recorded before them.
    difficulty: dict = field(default_factory=dict)
    # BARN's score, success * OT / clip(AT, 2 OT, 8 OT), and AT [s], the time on the
    # run's clock, for worlds with their own reference path (world=barn); None otherwise.
    barn_score: float | None = None
    barn_time: float | None = None
    # Sim time the run's clock started [s] (episode.clock_start_distance); 0 without
    # that rule; None if the robot never moved that far.
    clock_start: float | None = 0.0
    param_trace: list[dict] = field(default_factory=list)  # {"t": s, **params} per tuner call
    path: list[list[float]] = field(default_factory=list)  # [t, x, y] samples (record_trace)
    extra: dict = field(default_factory=dict)  # per-component timings and other details

    def to_dict(self) -> dict:
        return dataclasses.asdict(self)

    @classmethod
    def from_dict(cls, data: dict) -> EpisodeResult:
        names = {f.name for f in dataclasses.fields(cls)}
        return cls(**{k: v for k, v in data.items() if k in names})
