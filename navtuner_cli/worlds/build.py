"""Build a `World` from its spec: walls, holes, obstacles, start and goal.

Order of construction (each step draws from one generator seeded by
SeedSequence([seed, layout, tag]), so the same spec gives the same world, bit
for bit, in any process):

1. walls of the known map (the maze from its layout alone, or a data file);
2. the density regions' rho (nonuniform: drawn per region);
3. maze holes (a number: that fraction of removable blocks; None: from rho);
4. start and goal on the true walls-only map, inside one free component of the
   robot-radius-inflated grid;
5. obstacles, kept clear of start and goal;
6. a path check on the inflated true map; if start and goal got separated,
   another pair is drawn in one free component, and if none is found the
   obstacles are placed anew (bounded; a NavTunerError when it never works).

A BARN world (`world=barn`, `navtuner_cli.worlds.barn`) takes none of these steps:
its cylinders, goal and reference path come from the data file, and the seed
draws only the start pose's jitter, from its own stream.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import lru_cache

import numpy as np
from scipy.spatial import cKDTree

from navtuner_cli.errors import NavTunerError
from navtuner_cli.spec import EpisodeSpec, ObstacleSpec, WorldSpec
from navtuner_cli.worlds import barn, raster
from navtuner_cli.worlds.base import Obstacle, World
from navtuner_cli.worlds.grid import Grid
from navtuner_cli.worlds.maze import HOLE_FRACTION, choose_holes, maze_blocks, merge_blocks
from navtuner_cli.worlds.obstacles import (
    canonical_rho,
    draw_region_rhos,
    place_obstacles,
    region_index,
    requested_count,
    validate_obstacles,
)
from navtuner_cli.worlds.scene_data import FixedWorldData, goal_choices, load_world_data

_EPISODE_TAG = 0x776F726C  # "worl": keeps world draws apart from other users of the seed
_JITTER_TAG = 0x4A177E  # the start-pose jitter's own random stream
_BARN_TAG = 0x6261726E  # "barn": the start jitter's stream

# Maze start/goal rules (REFERENCE section 3, and the authors' generator, which
# measured the wall distance to wall block centres).
MAZE_START_MARGIN = 0.5  # start uniform in +-(size/2 - 0.5) [m]
MAZE_GOAL_MARGIN = 1.0  # goal uniform in +-(size/2 - 1.0) [m]
MAZE_WALL_DISTANCE = 1.0  # min distance from start/goal to a wall block centre [m]
MAZE_MIN_START_GOAL = 5.0  # [m]

OBSTACLE_ROUNDS = 5  # times obstacles are placed anew when no start/goal pair connects
POSE_BATCHES = 60  # batches of 64 candidate poses per start/goal draw
DENSITY_GRID_RESOLUTION = 0.5  # [m] of World.density


@dataclass
class _Scene:
    bounds: tuple[float, float, float, float]
    walls: np.ndarray
    true_walls: np.ndarray
    holes: np.ndarray
    zones: np.ndarray
    area: tuple[float, float, float, float]
    wall_centres: np.ndarray | None = None  # maze: block centres for the start/goal rule
    data: FixedWorldData | None = None


def _validate_world(world: WorldSpec, seed: int, robot_radius: float) -> None:
    if float(world.resolution) <= 0:
        raise NavTunerError(f"world.resolution must be positive, got {world.resolution}")
    if world.holes is not None and not 0.0 <= float(world.holes) <= 1.0:
        raise NavTunerError(f"world.holes must be null or in [0, 1], got {world.holes}")
    if int(world.max_obstacles) < 0:
        raise NavTunerError(f"world.max_obstacles must be >= 0, got {world.max_obstacles}")
    if int(world.layout) < 0:
        raise NavTunerError(f"world.layout must be >= 0, got {world.layout}")
    if int(seed) < 0:
        raise NavTunerError(f"seed must be >= 0, got {seed}")
    if float(robot_radius) <= 0:
        raise NavTunerError(f"robot radius must be positive, got {robot_radius}")


@lru_cache(maxsize=8)
def _maze_layout(size: float, block: float, cells: int, layout: int):
    """(blocks, merged wall rectangles, wall block centres) of a layout, read-only:
    they depend on the layout alone, so a process computes them once per layout."""
    blocks = maze_blocks(size, block, cells, layout)
    walls = merge_blocks(blocks.wall, blocks.origin, blocks.block)
    centres = blocks.centres(blocks.wall)
    for a in (blocks.wall, blocks.removable, walls, centres):
        a.setflags(write=False)
    return blocks, walls, centres


def _maze_scene(world: WorldSpec, obstacles: ObstacleSpec, requested: int, rho_regions, rng):
    blocks, walls, centres = _maze_layout(
        float(world.size), float(world.block), int(world.maze_cells), int(world.layout)
    )
    half = 0.5 * float(world.size)
    inner = half - float(world.block)
    area = (-inner, -inner, inner, inner)
    if world.holes is not None:
        frac = float(world.holes)
        hole_mask = choose_holes(blocks, lambda g: frac, rng)
    elif requested <= 0:
        hole_mask = np.zeros_like(blocks.wall)
    elif obstacles.placement == "uniform":
        frac = HOLE_FRACTION[canonical_rho(float(obstacles.rho))]
        hole_mask = choose_holes(blocks, lambda g: frac, rng)
    else:
        flat = rho_regions.ravel()
        hole_mask = choose_holes(
            blocks,
            lambda g: HOLE_FRACTION[float(flat[g])] if g >= 0 else 0.0,
            rng,
            region_of=lambda x, y: region_index(x, y, area, rho_regions.shape),
        )
    hy, hx = np.nonzero(hole_mask)
    return _Scene(
        bounds=(-half, -half, half, half),
        walls=walls.copy(),
        true_walls=merge_blocks(blocks.wall & ~hole_mask, blocks.origin, blocks.block),
        holes=blocks.rect(hy, hx),
        zones=np.array([area]),
        area=area,
        wall_centres=centres,
    )


def _fixed_scene(world: WorldSpec) -> _Scene:
    if not world.data:
        raise NavTunerError(
            f"unknown world {world.name!r}: use maze, campus, sector, office or barn "
            "(a fixed world needs world.data)"
        )
    data = load_world_data(world.data)
    return _Scene(
        bounds=data.bounds,
        walls=data.walls,
        true_walls=data.walls,
        holes=np.zeros((0, 4)),
        zones=data.zones,
        area=data.region_area,
        data=data,
    )


def _true_occupancy(scene: _Scene, obstacles, resolution: float) -> tuple[np.ndarray, Grid]:
    grid = raster.empty_grid(scene.bounds, resolution)
    occ = raster.rects_mask(scene.walls, grid)
    if len(scene.holes):
        occ &= ~raster.rects_mask(scene.holes, grid)
    if obstacles:
        occ |= raster.obstacles_mask(obstacles, grid)
    return occ, grid


@lru_cache(maxsize=8)
def _fixed_wall_labels(data: FixedWorldData, resolution: float, radius: float):
    # A fixed world's walls never change: its free components are computed once per process.
    scene = _Scene(data.bounds, data.walls, data.walls, np.zeros((0, 4)), data.zones,
                   data.region_area, data=data)  # fmt: skip
    occ, grid = _true_occupancy(scene, [], resolution)
    labels = raster.free_components(occ, resolution, radius)
    labels.setflags(write=False)
    return labels, grid


def _clear_of(points: np.ndarray, obstacles, clearance: float) -> np.ndarray:
    """Which (N, 2) points keep `clearance` plus each obstacle's radius from every obstacle."""
    if not obstacles:
        return np.ones(len(points), dtype=bool)
    ox = np.array([o.x for o in obstacles])
    oy = np.array([o.y for o in obstacles])
    orad = np.array([o.radius for o in obstacles])
    d = np.hypot(points[:, :1] - ox[None, :], points[:, 1:2] - oy[None, :])
    return (d >= clearance + orad[None, :]).all(axis=1)


def _labels_at(labels: np.ndarray, grid: Grid, pts: np.ndarray) -> np.ndarray:
    iy, ix = grid.world_to_cell(pts[:, 0], pts[:, 1])
    inside = grid.inside(iy, ix)
    out = np.zeros(len(pts), dtype=labels.dtype)
    out[inside] = labels[iy[inside], ix[inside]]
    return out


def _draw_maze_pair(scene, world, labels, grid, obstacles, clearance, rng):
    tree = cKDTree(scene.wall_centres)
    half = 0.5 * float(world.size)
    s_lim, g_lim = half - MAZE_START_MARGIN, half - MAZE_GOAL_MARGIN
    for _ in range(POSE_BATCHES):
        s = rng.uniform(-s_lim, s_lim, size=(64, 2))
        ok = tree.query(s)[0] >= MAZE_WALL_DISTANCE
        ok &= _clear_of(s, obstacles, clearance)
        lab = _labels_at(labels, grid, s)
        ok &= lab != 0
        idx = np.flatnonzero(ok)
        if len(idx) == 0:
            continue
        start, start_label = s[idx[0]], lab[idx[0]]
        for _ in range(4):
            g = rng.uniform(-g_lim, g_lim, size=(64, 2))
            gok = np.hypot(g[:, 0] - start[0], g[:, 1] - start[1]) >= MAZE_MIN_START_GOAL
            gok &= tree.query(g)[0] >= MAZE_WALL_DISTANCE
            gok &= _clear_of(g, obstacles, clearance)
            gok &= _labels_at(labels, grid, g) == start_label
            gidx = np.flatnonzero(gok)
            if len(gidx):
                yaw = float(rng.uniform(-np.pi, np.pi))
                yaw = np.pi if yaw <= -np.pi else yaw
                return (float(start[0]), float(start[1]), yaw), (
                    float(g[gidx[0], 0]),
                    float(g[gidx[0], 1]),
                )
    return None


def _draw_fixed_pair(scene, labels, grid, obstacles, clearance, rng, first: bool):
    data = scene.data
    pairs: list[tuple[int, int]]
    if first:
        i = int(rng.integers(len(data.starts)))
        choices = goal_choices(data, i)
        pairs = [(i, int(choices[int(rng.integers(len(choices)))]))]
    else:
        pairs = [(i, int(j)) for i in range(len(data.starts)) for j in goal_choices(data, i)]
        pairs = [pairs[k] for k in rng.permutation(len(pairs))]
    for i, j in pairs:
        s, g = data.starts[i], data.goals[j]
        pts = np.array([s[:2], g[:2]])
        if not _clear_of(pts, obstacles, clearance).all():
            continue
        lab = _labels_at(labels, grid, pts)
        if lab[0] != 0 and lab[0] == lab[1]:
            return (float(s[0]), float(s[1]), float(s[2])), (float(g[0]), float(g[1]))
    return None


def _barn_world(world: WorldSpec, obstacles: ObstacleSpec, seed: int, robot_radius: float) -> World:
    """BARN world `world.index`: its cylinders (unknown to the robot: the known map has
    no walls), its start pose jittered from the seed, its goal and reference path."""
    if requested_count(obstacles, world.max_obstacles) > 0:
        raise NavTunerError(
            "world barn holds its own obstacles: leave obstacles.count null and "
            "obstacles.fraction 0"
        )
    data = barn.load_world(world.data or barn.DATA_FILE, int(world.index))
    if not 0.0 <= float(world.yaw_jitter) <= 180.0 or float(world.start_jitter) < 0.0:
        raise NavTunerError(
            f"world.start_jitter must be >= 0 and world.yaw_jitter in [0, 180], got "
            f"{world.start_jitter} and {world.yaw_jitter}"
        )
    # Its own stream: the jitter of a seed is the same whatever else the world draws.
    rng = np.random.default_rng(
        np.random.SeedSequence([int(seed), int(world.index), _EPISODE_TAG, _BARN_TAG])
    )
    j, jy = float(world.start_jitter), math.radians(float(world.yaw_jitter))
    dx, dy = rng.uniform(-j, j, size=2)
    dyaw = rng.uniform(-jy, jy)
    sx, sy, syaw = barn.START
    start = (float(sx + dx), float(sy + dy), float(syaw + dyaw))
    size = 2.0 * data.radius
    obstacles_ = [Obstacle("cylinder_d015", float(x), float(y), size) for x, y in data.cylinders]
    gap = np.hypot(data.cylinders[:, 0] - start[0], data.cylinders[:, 1] - start[1]) - data.radius
    bx0, by0, bx1, by1 = barn.START_BOX
    if not (bx0 < start[0] < bx1 and by0 < start[1] < by1) or (
        len(gap) and gap.min() <= robot_radius
    ):
        raise NavTunerError(
            f"the jittered start ({start[0]:.3f}, {start[1]:.3f}) leaves BARN's start box or "
            f"touches a cylinder of world {world.index}: lower world.start_jitter "
            f"({world.start_jitter})"
        )
    n = len(obstacles_)
    w = World(
        name=world.name,
        bounds=barn.BOUNDS,
        walls=np.zeros((0, 4)),
        obstacles=obstacles_,
        start=start,
        goal=(float(barn.GOAL[0]), float(barn.GOAL[1])),
        seed=int(seed),
        requested=n,
        placed=n,
        layout=int(world.layout),
        rho=None,
        placement="fixed",
        meta={"resolution": float(world.resolution)},
        reference=data.path.copy(),
        index=int(world.index),
    )
    dgrid = raster.empty_grid(w.bounds, DENSITY_GRID_RESOLUTION)
    dgrid.data = np.full(dgrid.shape, np.nan)  # no density regions: BARN places nothing at random
    w.density = dgrid
    return w


def _jittered(start, goal, world: WorldSpec, seed: int, labels, grid):
    """`start` moved by up to world.start_jitter [m] per axis and world.yaw_jitter [deg],
    drawn from the seed in a stream of its own (so nothing else of the world moves):
    the same problem, perturbed. Without jitter, `start` as it is."""
    j, jy = float(world.start_jitter), math.radians(float(world.yaw_jitter))
    if j == 0.0 and jy == 0.0:
        return start
    if not 0.0 <= float(world.yaw_jitter) <= 180.0 or j < 0.0:
        raise NavTunerError(
            f"world.start_jitter must be >= 0 and world.yaw_jitter in [0, 180], got "
            f"{world.start_jitter} and {world.yaw_jitter}"
        )
    rng = np.random.default_rng(
        np.random.SeedSequence([int(seed), int(world.layout), _EPISODE_TAG, _JITTER_TAG])
    )
    dx, dy = rng.uniform(-j, j, size=2)
    moved = (float(start[0] + dx), float(start[1] + dy), float(start[2] + rng.uniform(-jy, jy)))
    if not raster.connected(labels, grid, moved[:2], goal):
        raise NavTunerError(
            f"the jittered start ({moved[0]:.3f}, {moved[1]:.3f}) of seed {seed} leaves the free "
            f"space around the start: lower world.start_jitter ({world.start_jitter})"
        )
    return moved


def build_world(
    world: WorldSpec, obstacles: ObstacleSpec, seed: int, robot_radius: float = 0.177
) -> World:
    """The world of one episode; same arguments => same world."""
    validate_obstacles(obstacles)
    _validate_world(world, seed, robot_radius)
    if world.name == "barn":
        return _barn_world(world, obstacles, seed, robot_radius)
    requested = requested_count(obstacles, world.max_obstacles)
    # One independent stream per stage: a stage's draws do not shift when an
    # earlier stage draws more or less (e.g. the same seed keeps its start/goal
    # across obstacle counts whenever they stay connected).
    root = np.random.SeedSequence([int(seed), int(world.layout), _EPISODE_TAG])
    rng_regions, rng_holes, rng_poses, rng_obstacles = (
        np.random.default_rng(s) for s in root.spawn(4)
    )
    rho_regions = draw_region_rhos(obstacles, rng_regions)
    if world.name == "maze":
        scene = _maze_scene(world, obstacles, requested, rho_regions, rng_holes)
    else:
        scene = _fixed_scene(world)

    res = float(world.resolution)
    clearance = float(obstacles.clearance)

    def draw(labels, grid, obs, first):
        if scene.data is None:
            return _draw_maze_pair(scene, world, labels, grid, obs, clearance, rng_poses)
        return _draw_fixed_pair(scene, labels, grid, obs, clearance, rng_poses, first)

    if scene.data is None:
        occ, grid = _true_occupancy(scene, [], res)
        labels = raster.free_components(occ, res, robot_radius)
    else:
        labels, grid = _fixed_wall_labels(scene.data, res, float(robot_radius))
    pair = draw(labels, grid, [], True)
    if pair is None:
        raise NavTunerError(f"no start/goal pose with a free path in world {world.name!r}")
    start, goal = pair
    result = None
    for _ in range(OBSTACLE_ROUNDS):
        result = place_obstacles(
            obstacles, requested, scene.bounds, scene.walls, scene.zones, scene.area,
            rho_regions, [start[:2], goal], rng_obstacles,
        )  # fmt: skip
        placed = len(result.obstacles)
        if obstacles.strict and placed < requested:
            raise NavTunerError(
                f"only {placed} of {requested} obstacles fit in {world.name} at "
                f"rho={obstacles.rho} ({obstacles.placement}, {obstacles.max_tries} tries); "
                "lower obstacles.count or obstacles.fraction, or set obstacles.strict=false"
            )
        occ, grid = _true_occupancy(scene, result.obstacles, res)
        labels = raster.free_components(occ, res, robot_radius)
        if raster.connected(labels, grid, start[:2], goal):
            break
        pair = draw(labels, grid, result.obstacles, False)
        if pair is not None:
            start, goal = pair
            break
    else:
        raise NavTunerError(
            f"no start/goal pair with a free path in {world.name} with {requested} obstacles at "
            f"rho={obstacles.rho} after {OBSTACLE_ROUNDS} placements; use fewer obstacles"
        )

    start = _jittered(start, goal, world, seed, labels, grid)
    w = World(
        name=world.name,
        bounds=tuple(float(v) for v in scene.bounds),
        walls=scene.walls,
        obstacles=result.obstacles,
        start=start,
        goal=goal,
        seed=int(seed),
        requested=requested,
        placed=len(result.obstacles),
        holes=scene.holes,
        true_walls=scene.true_walls,
        layout=int(world.layout),
        rho=None if obstacles.placement == "nonuniform" else canonical_rho(float(obstacles.rho)),
        placement=obstacles.placement,
        zones=scene.zones,
        region_area=tuple(float(v) for v in scene.area),
        rho_regions=rho_regions,
        meta={
            "resolution": res,
            "quota": result.quota.tolist(),
            "placed_per_region": result.per_region.tolist(),
        },
    )
    dgrid = raster.empty_grid(w.bounds, DENSITY_GRID_RESOLUTION)
    iy, ix = np.mgrid[0 : dgrid.shape[0], 0 : dgrid.shape[1]]
    cx, cy = dgrid.cell_to_world(iy, ix)
    dgrid.data = np.asarray(w.density_at(cx, cy), dtype=float)
    w.density = dgrid
    return w


def world_from_spec(spec: EpisodeSpec) -> World:
    return build_world(spec.world, spec.obstacles, spec.seed, spec.robot.radius)
