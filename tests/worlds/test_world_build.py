"""World building: determinism, start/goal rules, paths, fixed worlds, grids, density."""

import json

import numpy as np
import pytest
from scipy import ndimage
from scipy.spatial import cKDTree

from navtuner_cli.config import load_spec
from navtuner_cli.errors import NavTunerError
from navtuner_cli.spec import ObstacleSpec, WorldSpec
from navtuner_cli.worlds import raster
from navtuner_cli.worlds.base import OBSTACLE_TYPES
from navtuner_cli.worlds.build import build_world, world_from_spec
from navtuner_cli.worlds.maze import maze_blocks, merge_blocks
from navtuner_cli.worlds.obstacles import _Sampler, region_index
from navtuner_cli.worlds.scene_data import goal_choices, load_world_data


def _json(w):
    return json.dumps(w.to_dict(), sort_keys=True)


def test_same_seed_same_world_different_seed_different_world():
    spec = ObstacleSpec(count=120, placement="nonuniform", types=["box_030", "cylinder_d010"])
    a = build_world(WorldSpec(), spec, seed=11)
    b = build_world(WorldSpec(), spec, seed=11)
    c = build_world(WorldSpec(), spec, seed=12)
    assert _json(a) == _json(b)
    assert _json(a) != _json(c)
    assert a.start != c.start and a.obstacles != c.obstacles


def test_to_dict_has_the_documented_keys():
    d = build_world(WorldSpec(), ObstacleSpec(count=10, rho=1.25), seed=1).to_dict()
    for key in (
        "world",
        "bounds",
        "walls",
        "obstacles",
        "start",
        "goal",
        "seed",
        "requested",
        "placed",
        "holes",
        "layout",
        "rho",
        "placement",
    ):
        assert key in d
    assert d["bounds"] == [-10.0, -10.0, 10.0, 10.0]
    assert set(d["obstacles"][0]) == {"type", "x", "y", "size"}
    assert len(d["start"]) == 3 and len(d["goal"]) == 2
    assert d["requested"] == d["placed"] == 10 and d["rho"] == 1.25


def test_maze_start_goal_rules_and_path_for_many_seeds():
    centres = cKDTree(maze_blocks(20.0, 0.5, 7, 0).centres(maze_blocks(20.0, 0.5, 7, 0).wall))
    for seed in range(12):
        w = build_world(WorldSpec(), ObstacleSpec(count=150, rho=0.75), seed=seed)
        sx, sy, yaw = w.start
        gx, gy = w.goal
        assert abs(sx) <= 9.5 and abs(sy) <= 9.5
        assert abs(gx) <= 9.0 and abs(gy) <= 9.0
        assert centres.query([sx, sy])[0] >= 1.0 and centres.query([gx, gy])[0] >= 1.0
        assert np.hypot(gx - sx, gy - sy) >= 5.0
        assert -np.pi < yaw <= np.pi
        occ = w.occupancy(0.05)
        labels = raster.free_components(occ.data, 0.05, 0.177)
        assert raster.connected(labels, occ, w.start[:2], w.goal)


def test_free_components_on_a_crafted_grid():
    grid = raster.empty_grid((0, 0, 2, 1), 0.1)
    occ = raster.rects_mask([[0.95, 0, 1.05, 1]], grid)  # a wall splits the room
    labels = raster.free_components(occ, 0.1, 0.15)
    assert not raster.connected(labels, grid, (0.4, 0.5), (1.6, 0.5))
    occ2 = raster.rects_mask([[0.95, 0, 1.05, 0.5]], grid)  # a 0.5 m gap above it
    labels2 = raster.free_components(occ2, 0.1, 0.15)
    assert raster.connected(labels2, grid, (0.4, 0.5), (1.6, 0.5))
    # The gap is too narrow for a 0.3 m radius robot.
    assert not raster.connected(
        raster.free_components(occ2, 0.1, 0.3), grid, (0.4, 0.5), (1.6, 0.5)
    )


def test_rasterisation_marks_exact_cells():
    grid = raster.empty_grid((0, 0, 1, 1), 0.1)
    m = raster.rects_mask([[0.2, 0.3, 0.5, 0.4]], grid)
    assert m.sum() == 3 and m[3, 2:5].all()
    tiny = raster.rects_mask([[0.52, 0.52, 0.55, 0.55]], grid)  # thinner than a cell
    assert tiny.sum() == 1 and tiny[5, 5]
    disc = raster.shapes_mask(np.array([0.5]), np.array([0.5]), np.array([0.3]),
                              np.array([False]), grid)  # fmt: skip
    assert disc.sum() == 4 and disc[4:6, 4:6].all()  # centres at 0.05 m offsets, r = 0.15
    box = raster.shapes_mask(np.array([0.5]), np.array([0.5]), np.array([0.5]),
                             np.array([True]), grid)  # fmt: skip
    assert box.sum() == 16  # cells with centres in (0.25, 0.75)^2


def test_occupancy_shapes_and_known_wall_cell():
    w = build_world(WorldSpec(), ObstacleSpec(count=50, rho=1.0), seed=0)
    g = w.occupancy(0.05)
    assert g.shape == (400, 400) and g.data.dtype == bool
    iy, ix = g.world_to_cell(-9.75, 0.0)  # outer wall
    assert g.data[iy, ix]
    o = w.obstacles[0]
    iy, ix = g.world_to_cell(o.x, o.y)
    assert g.data[iy, ix] and not w.occupancy(0.05, obstacles=False).data[iy, ix]
    assert w.occupancy(0.1).shape == (200, 200)


@pytest.mark.parametrize("name, shape, zones_inside",
                         [("campus", (740, 720), None), ("sector", (560, 540), (-8.5, -9.5, 8.5, 9.5)),
                          ("office", (655, 920), None)])  # fmt: skip
def test_fixed_worlds_build_from_data(name, shape, zones_inside):
    spec = load_spec([f"world={name}", "obstacles.fraction=0.25", "seed=2"])
    w = world_from_spec(spec)
    res = spec.world.resolution
    g = w.occupancy(res)
    if name == "office":
        assert res == 0.1 and spec.world.max_obstacles == 500
    assert g.shape == shape
    assert w.requested == round(0.25 * spec.world.max_obstacles) == w.placed
    for o in w.obstacles:
        assert ((w.zones[:, 0] <= o.x) & (o.x <= w.zones[:, 2])
                & (w.zones[:, 1] <= o.y) & (o.y <= w.zones[:, 3])).any()  # fmt: skip
    if zones_inside is not None:
        xy = np.array([[o.x, o.y] for o in w.obstacles])
        assert (np.abs(xy[:, 0]) <= 8.5).all() and (np.abs(xy[:, 1]) <= 9.5).all()
    labels = raster.free_components(g.data, res, 0.177)
    assert raster.connected(labels, g, w.start[:2], w.goal)


@pytest.mark.parametrize(
    "name, n_starts, n_goals", [("campus", 10, 10), ("sector", 7, 7), ("office", 8, 8)]
)
def test_fixed_world_poses_are_free_and_connected(name, n_starts, n_goals):
    spec = load_spec([f"world={name}"])
    data = load_world_data(spec.world.data)
    assert len(data.starts) == n_starts and len(data.goals) == n_goals
    grid = raster.empty_grid(data.bounds, 0.05)
    labels = raster.free_components(raster.rects_mask(data.walls, grid), 0.05, 0.3)
    poses = np.vstack([data.starts[:, :2], data.goals[:, :2]])
    lab = labels[grid.world_to_cell(poses[:, 0], poses[:, 1])]
    assert (lab != 0).all() and len(np.unique(lab)) == 1


def test_office_goal_is_one_of_the_three_nearest_and_doors_fit_the_robot():
    spec = load_spec(["world=office"])
    data = load_world_data(spec.world.data)
    for seed in range(6):
        w = build_world(spec.world, spec.obstacles, seed=seed)
        i = int(np.flatnonzero((data.starts[:, :2] == w.start[:2]).all(axis=1))[0])
        d = np.hypot(*(data.starts[:, :2] - data.starts[i, :2]).T)
        nearest = np.argsort(d)[1:4]
        assert any(np.allclose(data.starts[k, :2], w.goal) for k in nearest)
        assert len(goal_choices(data, i)) == 3
    # Every room is reachable through a door by a robot of radius 0.177 m + margin.
    grid = raster.empty_grid(data.bounds, 0.05)
    free = raster.free_components(raster.rects_mask(data.walls, grid), 0.05, 0.45)
    rooms = [(-40.0, 26.0), (40.0, -25.0), (-20.0, -25.0), (25.0, 25.0), (-35.0, -5.5)]
    lab = [free[grid.world_to_cell(x, y)] for x, y in rooms]
    assert all(v != 0 for v in lab) and len(set(lab)) == 1


def test_sector_paths_cross_the_obstacle_field():
    spec = load_spec(["world=sector"])
    data = load_world_data(spec.world.data)
    grid = raster.empty_grid(data.bounds, 0.1)
    walls = np.vstack([data.walls, data.zones])  # block the field
    labels = raster.free_components(raster.rects_mask(walls, grid), 0.1, 0.177)
    lab = labels[grid.world_to_cell(data.starts[:, 0], data.starts[:, 1])]
    assert len(np.unique(lab)) == len(data.starts)  # no way around the field


def test_density_at_returns_region_rho_and_nan_elsewhere():
    w = build_world(WorldSpec(), ObstacleSpec(count=50, placement="nonuniform"), seed=8)
    ax0, ay0, ax1, ay1 = w.region_area
    n = w.rho_regions.shape[0]
    side = (ax1 - ax0) / n
    for iy in range(n):
        for ix in range(n):
            x, y = ax0 + (ix + 0.5) * side, ay0 + (iy + 0.5) * side
            assert w.density_at(x, y) == w.rho_regions[iy, ix]
    assert np.isnan(w.density_at(-9.9, 0.0))  # outer wall, outside the obstacle area
    empty = build_world(WorldSpec(), ObstacleSpec(count=0), seed=8)
    assert np.isnan(empty.density_at(0.0, 0.0))
    uni = build_world(WorldSpec(), ObstacleSpec(count=20, rho=1.25), seed=8)
    assert (uni.density_at(np.array([-5.0, 0.0, 7.0]), np.array([0.0, 3.0, -8.0])) == 1.25).all()
    campus = world_from_spec(load_spec(["world=campus", "obstacles.count=20"]))
    assert np.isnan(campus.density_at(-13.0, 13.0))  # inside a building, no zone
    assert campus.density_at(0.0, 8.0) == 1.0
    assert w.density is not None and w.density.shape == (40, 40)


def test_unknown_world_and_missing_data_are_user_errors():
    with pytest.raises(NavTunerError, match="unknown world 'moon'"):
        build_world(WorldSpec(name="moon"), ObstacleSpec(), seed=0)
    with pytest.raises(NavTunerError, match="not found"):
        build_world(WorldSpec(name="campus", data="nowhere.yaml"), ObstacleSpec(), seed=0)


# Compiled rasterisation against the plain algorithms it replaced, compared exactly:
# rectangle painting, free components (distance transform and labelling), the
# maze's block merging and the cached obstacle candidate cells.

# ------------------------------------------------------------------ references


def _rects_mask_reference(rects, grid, rule):
    """A 2-D difference array: +1/-1 at the span corners, two cumulative sums."""
    ny, nx = grid.data.shape
    rects = np.asarray(rects, dtype=float).reshape(-1, 4)
    if len(rects) == 0:
        return np.zeros((ny, nx), dtype=bool)
    x0, y0 = grid.origin
    ix0, ix1 = raster._spans(rects[:, 0], rects[:, 2], x0, grid.resolution, nx, rule)
    iy0, iy1 = raster._spans(rects[:, 1], rects[:, 3], y0, grid.resolution, ny, rule)
    keep = (ix1 > ix0) & (iy1 > iy0)
    ix0, ix1, iy0, iy1 = ix0[keep], ix1[keep], iy0[keep], iy1[keep]
    diff = np.zeros((ny + 1, nx + 1), dtype=np.int64)
    np.add.at(diff, (iy0, ix0), 1)
    np.add.at(diff, (iy0, ix1), -1)
    np.add.at(diff, (iy1, ix0), -1)
    np.add.at(diff, (iy1, ix1), 1)
    return np.cumsum(np.cumsum(diff, axis=0), axis=1)[:ny, :nx] > 0


def _free_components_reference(occupied, resolution, radius):
    """scipy's distance transform of the padded grid, thresholded, then scipy's labels."""
    padded = np.pad(~occupied, 1, constant_values=False)
    clearance = ndimage.distance_transform_edt(padded)[1:-1, 1:-1] * resolution
    labels, _ = ndimage.label(clearance > radius + 1e-9)
    return labels


def _merge_blocks_reference(mask, origin, block):
    """Row runs kept open while the next row holds the identical run."""
    n_rows = mask.shape[0]
    d = np.diff(np.pad(mask.astype(np.int8), ((0, 0), (1, 1))), axis=1)
    open_runs, rects = {}, []
    for iy in range(n_rows + 1):
        runs = set()
        if iy < n_rows:
            runs = set(zip(np.flatnonzero(d[iy] == 1).tolist(),
                           np.flatnonzero(d[iy] == -1).tolist(), strict=True))  # fmt: skip
        for run in list(open_runs):
            if run not in runs:
                rects.append((run[0], open_runs.pop(run), run[1], iy))
        for run in runs:
            open_runs.setdefault(run, iy)
    rects.sort(key=lambda r: (r[1], r[0]))
    a = np.asarray(rects, dtype=float).reshape(-1, 4)
    return np.column_stack([origin[0] + a[:, 0] * block, origin[1] + a[:, 1] * block,
                            origin[0] + a[:, 2] * block, origin[1] + a[:, 3] * block])  # fmt: skip


# ------------------------------------------------------------------ rectangles


@pytest.mark.parametrize("rule", ["centre", "overlap", "inside"])
def test_rects_mask_equals_difference_array(rule):
    rng = np.random.default_rng(sum(map(ord, rule)))
    for _ in range(150):
        grid = raster.empty_grid((-3.0, -2.0, 4.0, 5.0), float(rng.choice([0.05, 0.1, 0.3])))
        rects = rng.uniform(-4.0, 6.0, size=(int(rng.integers(0, 30)), 4))
        rects[:, 2:] = rects[:, :2] + rng.uniform(-0.5, 3.0, size=(len(rects), 2))
        got = raster.rects_mask(rects, grid, rule)
        assert got.dtype == bool and got.shape == grid.data.shape
        np.testing.assert_array_equal(got, _rects_mask_reference(rects, grid, rule))


# ------------------------------------------------------------------ free components


def test_free_components_equal_scipy_transform_and_labels():
    rng = np.random.default_rng(5)
    n = 0
    for shape in [(1, 1), (1, 7), (9, 1), (5, 6), (40, 33), (90, 120)]:
        for density in (0.0, 0.001, 0.01, 0.05, 0.3, 0.9):
            occ = rng.random(shape) < density
            for res in (0.05, 0.1, 0.037, 1.0):
                # Ties: radii on exact cell distances, and just off them.
                for r in (-0.3, 0.0, 0.05, 0.1, 0.15, 0.177, 0.3, 0.45, 2.0, 100.0,
                          np.sqrt(5.0) * res, np.nextafter(2 * res, 0.0)):  # fmt: skip
                    got = raster.free_components(occ, res, r)
                    want = _free_components_reference(occ, res, r)
                    assert got.dtype == want.dtype
                    np.testing.assert_array_equal(got, want, err_msg=f"{shape} {density} {res} {r}")
                    n += 1
    assert n == 6 * 6 * 4 * 12


def test_free_components_on_maze_worlds():
    for seed in range(3):
        w = build_world(WorldSpec(), ObstacleSpec(fraction=1.0, rho=1.0), seed=seed)
        for obstacles in (False, True):
            occ = w.occupancy(0.05, obstacles=obstacles).data
            np.testing.assert_array_equal(
                raster.free_components(occ, 0.05, 0.177),
                _free_components_reference(occ, 0.05, 0.177),
            )


def test_label4_equals_scipy_label():
    rng = np.random.default_rng(9)
    for _ in range(300):
        shape = tuple(int(v) for v in rng.integers(1, 80, size=2))
        free = rng.random(shape) < rng.choice([0.3, 0.5, 0.6, 0.8, 0.95, 1.0])
        got = raster.label4(free)
        assert got.dtype == np.int32
        np.testing.assert_array_equal(got, ndimage.label(free)[0])


# ------------------------------------------------------------------ maze blocks


def test_merge_blocks_equals_open_run_sweep():
    rng = np.random.default_rng(3)
    masks = [maze_blocks(20.0, 0.5, 7, k).wall for k in range(4)]
    masks += [m & (rng.random(m.shape) < 0.9) for m in masks]
    for shape in [(1, 1), (1, 5), (5, 1), (3, 3), (10, 12), (40, 40), (80, 37)]:
        for density in (0.0, 0.1, 0.5, 0.8, 0.97, 1.0):
            m = rng.random(shape) < density
            masks += [m, np.repeat(m[::3], 3, axis=0)[: shape[0]]]  # stacked identical runs
    for m in masks:
        got = merge_blocks(m, (-10.0, -10.0), 0.5)
        want = _merge_blocks_reference(m, (-10.0, -10.0), 0.5)
        assert got.shape == want.shape
        np.testing.assert_array_equal(got, want)


# ------------------------------------------------------------------ obstacle candidates


def test_sampler_candidates_equal_direct_construction():
    bounds, area = (-4.0, -4.0, 4.0, 4.0), (-3.5, -3.5, 3.5, 3.5)
    one = np.array([[-4.0, -4.0, 4.0, -3.6], [-1.0, -0.2, 2.0, 0.2]])
    other = np.array([[-4.0, -4.0, 4.0, -3.6], [-1.0, -0.2, 2.0, 0.25]])
    zones = np.array([[-3.6, -3.6, 3.6, 3.6]])
    rho = np.full((3, 3), 1.0)
    spec = ObstacleSpec(types=["box_030", "cylinder_d010"])
    for walls in (one, other, one, other):  # the last two read the cache
        s = _Sampler(spec, bounds, walls, zones, area, rho, [(0.0, 0.0)])
        grid = raster.empty_grid(bounds, s.grid.resolution)
        zone_cells = raster.rects_mask(zones, grid, rule="inside")
        np.testing.assert_array_equal(s.zone_cells, zone_cells)
        ny, nx = grid.data.shape
        cx, cy = grid.cell_to_world(*np.mgrid[0:ny, 0:nx])
        region = region_index(cx, cy, area, rho.shape).ravel()
        np.testing.assert_array_equal(s.region_of_cell, region)
        for k, t in enumerate(spec.types):
            half = 0.5 * OBSTACLE_TYPES[t][1]
            blocked = raster.rects_mask(walls + [-half, -half, half, half], grid, rule="overlap")
            allowed = np.flatnonzero((zone_cells & ~blocked).ravel())
            np.testing.assert_array_equal(s.cells[k], allowed)
            np.testing.assert_array_equal(s.cell_region[k], region[allowed])
        weights = np.bincount(region[zone_cells.ravel() & (region >= 0)], minlength=rho.size)
        np.testing.assert_array_equal(s.region_weights(), weights.reshape(rho.shape))
