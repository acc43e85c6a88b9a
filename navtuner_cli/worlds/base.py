"""The `World` value: what every other layer knows about a scene."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from navtuner_cli.worlds.grid import Grid

# Obstacle types of the study: shape and characteristic size [m]
# (diameter for cylinders, side for boxes).
OBSTACLE_TYPES: dict[str, tuple[str, float]] = {
    "cylinder_r015": ("cylinder", 0.30),  # training obstacle, r = 0.15 m
    "box_030": ("box", 0.30),
    "box_015": ("box", 0.15),
    "cylinder_d030": ("cylinder", 0.30),
    "cylinder_d010": ("cylinder", 0.10),
}


@dataclass(frozen=True)
class Obstacle:
    type: str  # a key of OBSTACLE_TYPES
    x: float  # centre [m]
    y: float  # centre [m]
    size: float  # diameter (cylinder) or side (box, axis-aligned) [m]

    @property
    def shape(self) -> str:
        return OBSTACLE_TYPES[self.type][0]


@dataclass
class World:
    name: str
    bounds: tuple[float, float, float, float]  # xmin, ymin, xmax, ymax [m]
    walls: np.ndarray  # (N, 4) rectangles xmin, ymin, xmax, ymax [m]: the known map
    obstacles: list[Obstacle]
    start: tuple[float, float, float]  # x, y [m], yaw [rad]
    goal: tuple[float, float]  # x, y [m]
    seed: int
    requested: int  # obstacles asked for
    placed: int  # obstacles actually placed
    # Local density field: rho [m] (minimum inter-obstacle distance) per region,
    # on a regular grid over `bounds`; NaN where no random obstacles were placed.
    density: Grid | None = None
    meta: dict = field(default_factory=dict)
