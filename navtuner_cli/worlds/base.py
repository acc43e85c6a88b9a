"""The `World` value: what every other layer knows about a scene.

A world is plain data: the known map (`walls`), the wall blocks that are
missing in reality (`holes`), the random obstacles, start and goal, and the
local obstacle density field the oracle tuner queries. It rasterises itself to
occupancy grids; building one from a spec lives in `navtuner_cli.worlds.build`.
"""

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
    "cylinder_d015": ("cylinder", 0.15),  # BARN's cylinders, r = 0.075 m
}

# Minimum inter-obstacle distances of the study [m] (REFERENCE section 3).
RHO_VALUES: tuple[float, ...] = (0.75, 1.0, 1.25, 1.5)


@dataclass(frozen=True)
class Obstacle:
    type: str  # a key of OBSTACLE_TYPES
    x: float  # centre [m]
    y: float  # centre [m]
    size: float  # diameter (cylinder) or side (box, axis-aligned) [m]

    @property
    def shape(self) -> str:
        return OBSTACLE_TYPES[self.type][0]

    @property
    def radius(self) -> float:
        """Radius of the smallest circle around the footprint [m]."""
        half = 0.5 * self.size
        return half * np.sqrt(2.0) if self.shape == "box" else half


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
    # Local density field sampled on a regular grid over `bounds` (cell centres),
    # rho [m] or NaN; `density_at` is the exact query.
    density: Grid | None = None
    meta: dict = field(default_factory=dict)
    # Wall blocks of the known map that are absent in reality, (H, 4) rectangles.
    holes: np.ndarray = field(default_factory=lambda: np.zeros((0, 4)))
    # Walls as they really are (known walls minus holes), merged rectangles (M, 4).
    true_walls: np.ndarray | None = None
    layout: int = 0
    rho: float | None = None  # uniform rho [m]; None for nonuniform placement
    placement: str = "uniform"
    # Where random obstacles may stand: (Z, 4) rectangles.
    zones: np.ndarray = field(default_factory=lambda: np.zeros((0, 4)))
    # Density regions: a rectangle split into rho_regions.shape cells (rows = y).
    region_area: tuple[float, float, float, float] | None = None
    rho_regions: np.ndarray | None = None  # (ny, nx) rho [m] per region
    # A benchmark world's own reference path, (K, 2) [m] (BARN's path file), whose
    # length sets the benchmark's score; l_min, SPL and the difficulty metrics keep the
    # true-map shortest path of every world. `index`: the world's index in its dataset.
    reference: np.ndarray | None = None
    index: int | None = None

    def __post_init__(self) -> None:
        self.walls = np.asarray(self.walls, dtype=float).reshape(-1, 4)
        self.holes = np.asarray(self.holes, dtype=float).reshape(-1, 4)
        self.zones = np.asarray(self.zones, dtype=float).reshape(-1, 4)
        if self.reference is not None:
            self.reference = np.asarray(self.reference, dtype=float).reshape(-1, 2)
        if self.true_walls is None:
            self.true_walls = self.walls.copy()
        else:
            self.true_walls = np.asarray(self.true_walls, dtype=float).reshape(-1, 4)

    # ------------------------------------------------------------------ density

    def density_at(self, x, y):
        """rho [m] of the density region containing each point; NaN where no
        random obstacles were requested or outside the obstacle zones."""
        x = np.asarray(x, dtype=float)
        y = np.asarray(y, dtype=float)
        out = np.full(np.broadcast(x, y).shape, np.nan)
        if self.requested <= 0 or self.rho_regions is None or self.region_area is None:
            return out if out.ndim else float(out)
        x, y = np.broadcast_arrays(x, y)
        ny, nx = self.rho_regions.shape
        ax0, ay0, ax1, ay1 = self.region_area
        fx = (x - ax0) / (ax1 - ax0)
        fy = (y - ay0) / (ay1 - ay0)
        ix = np.clip(np.floor(fx * nx).astype(np.int64), 0, nx - 1)
        iy = np.clip(np.floor(fy * ny).astype(np.int64), 0, ny - 1)
        inside = (fx >= 0) & (fx <= 1) & (fy >= 0) & (fy <= 1)
        if len(self.zones):
            z = self.zones
            in_zone = (
                (x[..., None] >= z[:, 0])
                & (x[..., None] <= z[:, 2])
                & (y[..., None] >= z[:, 1])
                & (y[..., None] <= z[:, 3])
            ).any(axis=-1)
            inside &= in_zone
        out = np.where(inside, self.rho_regions[iy, ix], np.nan)
        return out if out.ndim else float(out)

    # ---------------------------------------------------------------- occupancy

    def occupancy(self, resolution: float, obstacles: bool = True) -> Grid:
        """Occupancy grid over `bounds` (True = occupied).

        `obstacles=False` is the known map: every wall of the layout, holes
        included, no random obstacles. `obstacles=True` is the true map: walls
        minus holes plus the obstacles drawn by their real shape.
        """
        from navtuner_cli.worlds import raster

        grid = raster.empty_grid(self.bounds, resolution)
        occ = raster.rects_mask(self.walls, grid)
        if obstacles:
            if len(self.holes):
                occ &= ~raster.rects_mask(self.holes, grid)
            occ |= raster.obstacles_mask(self.obstacles, grid)
        grid.data = occ
        return grid

    # --------------------------------------------------------------------- JSON

    def to_dict(self) -> dict:
        """The whole world as JSON-ready plain data (what `navtuner world info --json` prints)."""

        def rects(a) -> list[list[float]]:
            return [[float(v) for v in r] for r in np.asarray(a).reshape(-1, 4)]

        density = None
        if self.rho_regions is not None and self.region_area is not None:
            density = {
                "area": [float(v) for v in self.region_area],
                "rho": [[float(v) for v in row] for row in self.rho_regions],
            }
        out = {
            "world": self.name,
            "layout": int(self.layout),
            "seed": int(self.seed),
            "bounds": [float(v) for v in self.bounds],
            "walls": rects(self.walls),
            "holes": rects(self.holes),
            "obstacles": [
                {"type": o.type, "x": float(o.x), "y": float(o.y), "size": float(o.size)}
                for o in self.obstacles
            ],
            "start": [float(v) for v in self.start],
            "goal": [float(v) for v in self.goal],
            "requested": int(self.requested),
            "placed": int(self.placed),
            "rho": None if self.rho is None else float(self.rho),
            "placement": self.placement,
            "zones": rects(self.zones),
            "density": density,
        }
        if self.index is not None:
            out["index"] = int(self.index)
        if self.reference is not None:
            out["reference"] = [[float(v) for v in p] for p in self.reference]
        return out
