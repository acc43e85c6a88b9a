"""Exact equivalence of the fast costmap, planner and navigator kernels with the
plain numpy / scipy computations they stand in for: full inflation against the
Euclidean transform, incremental updates against a rebuild, the reference
planner's dilation against an EDT threshold, and the per-cycle helpers
(changed cells, cost-to-go lookup, blocked path ahead)."""

import numpy as np
import pytest
from planner_warmup import warmup
from scipy import ndimage

from navtuner_cli.nav import _numba_costmap as _k
from navtuner_cli.nav import _numba_search as _s
from navtuner_cli.nav.costmap import Costmap, inflation_cost
from navtuner_cli.nav.global_planner import GlobalPlanner
from navtuner_cli.nav.navigator import _path_ahead_blocked
from navtuner_cli.nav.reference import inflated_blocked
from navtuner_cli.worlds.grid import Grid

# (robot_radius, inflation_radius, cost_scaling, resolution); the second has the
# robot radius above the inflation radius (kernel radius = robot radius), the
# third a kernel radius on an exact multiple of the resolution.
PARAMS = [(0.177, 0.5, 10.0, 0.05), (0.3, 0.2, 3.0, 0.1), (0.1, 0.25, 10.0, 0.05)]


@pytest.fixture(scope="module", autouse=True)
def _compiled():
    warmup()


def _costmap(lethal, params, origin=(0.0, 0.0)):
    rr, ir, cs, res = params
    grid = Grid(data=np.asarray(lethal, dtype=bool).copy(), origin=origin, resolution=res)
    return Costmap(grid, robot_radius=rr, inflation_radius=ir, cost_scaling=cs)


def _edt_reference(cm):
    """(dist, cost) of every cell by the exact Euclidean transform, cut at the kernel radius."""
    if cm.lethal.any():
        d = ndimage.distance_transform_edt(~cm.lethal) * cm.resolution
    else:
        d = np.full(cm.lethal.shape, np.inf)
    d = np.where(d <= cm._radius, d, np.inf)
    cost = inflation_cost(d, cm.robot_radius, cm.inflation_radius, cm.cost_scaling)
    return d.astype(np.float32), np.asarray(cost, dtype=np.float32)


def _assert_equals_edt(cm):
    """`dist`/`cost` of `cm` (as built by `inflate_all`) equal the EDT's, exactly."""
    dist, cost = _edt_reference(cm)
    np.testing.assert_array_equal(cm.dist, dist)
    np.testing.assert_array_equal(cm.cost, cost)


def _random_grids(rng):
    shapes = [(37, 53), (1, 40), (40, 1), (2, 2), (64, 64)]
    for shape in shapes:
        for density in (0.002, 0.03, 0.15, 0.5, 0.9, 0.99):
            yield rng.random(shape) < density
    # Lethal borders (cells on every edge of the map) and blobs touching them.
    g = np.zeros((30, 45), dtype=bool)
    g[0, :] = g[-1, :] = g[:, 0] = g[:, -1] = True
    yield g
    g = np.zeros((30, 45), dtype=bool)
    g[:6, :7] = g[-4:, -9:] = g[12:19, 40:] = True  # solid blocks in corners and on an edge
    g[15, 20] = True
    yield g
    g = np.zeros((30, 45), dtype=bool)
    g[rng.integers(0, 30, 12), 0] = True
    g[-1, rng.integers(0, 45, 12)] = True
    yield g
    yield np.zeros((25, 31), dtype=bool)  # empty: all free, no inflation
    yield np.ones((25, 31), dtype=bool)  # full: no free cell at all


@pytest.mark.parametrize("params", PARAMS)
def test_inflate_all_equals_edt_on_random_grids(params):
    rng = np.random.default_rng(11)
    n_inflated = 0
    for lethal in _random_grids(rng):
        cm = _costmap(lethal, params)
        _assert_equals_edt(cm)
        n_inflated += int(((cm.dist > 0) & (cm.dist < np.inf)).sum())
    assert n_inflated > 1000  # the grids exercise the kernel band, not only lethal cells


def test_inflate_all_empty_and_full_grids():
    cm = _costmap(np.zeros((9, 13), dtype=bool), PARAMS[0])
    assert np.all(cm.dist == np.inf) and np.all(cm.cost == 0.0)
    cm = _costmap(np.ones((9, 13), dtype=bool), PARAMS[0])
    assert np.all(cm.dist == 0.0) and np.all(cm.cost == np.inf)


@pytest.mark.parametrize("world", ["maze", "office"])
def test_inflate_all_equals_edt_on_world_known_maps(world):
    from navtuner_cli.config import load_spec
    from navtuner_cli.worlds.build import world_from_spec

    spec = load_spec([f"world={world}"])
    known = world_from_spec(spec).occupancy(spec.world.resolution, obstacles=False)
    params = (
        spec.robot.radius,
        spec.planner.costmap_inflation_radius,
        spec.planner.costmap_cost_scaling,
        spec.world.resolution,
    )
    cm = _costmap(known.data, params, origin=known.origin)
    assert cm.lethal.any() and np.isfinite(cm.cost).any()
    _assert_equals_edt(cm)


# ------------------------------------------------------------------ incremental updates


def _random_scan(rng, cm, n_rays=48):
    """A synthetic scan from a random free-ish pose: returns, no-returns and NaNs."""
    ny, nx = cm.lethal.shape
    res = cm.resolution
    ox, oy = cm.grid.origin
    pose = (
        ox + rng.uniform(0.1, 0.9) * nx * res,
        oy + rng.uniform(0.1, 0.9) * ny * res,
        rng.uniform(-np.pi, np.pi),
    )
    angles = np.sort(rng.uniform(-0.5, 0.5, n_rays))
    ranges = rng.uniform(0.2, 2.5, n_rays)
    ranges[rng.random(n_rays) < 0.2] = 4.0  # no return: clears up to range_max
    ranges[rng.random(n_rays) < 0.05] = np.nan
    return pose, ranges, angles


@pytest.mark.parametrize("params", PARAMS[:2])
def test_incremental_marks_and_clears_equal_a_fresh_costmap(params):
    rng = np.random.default_rng(5)
    ny, nx = 48, 57
    lethal = rng.random((ny, nx)) < 0.03
    lethal[0, :] = lethal[:, -1] = True
    lethal[20:26, 10:18] = True  # a block whose interior cells get exposed by clears
    cm = _costmap(lethal, params)
    n_cleared = n_marked = 0
    for step in range(60):
        before = cm.cost.copy()
        n_dec = len(cm.decreases)
        kind = step % 4
        if kind == 0:  # clear random lethal cells, some in clusters
            cells = np.argwhere(cm.lethal)
            pick = cells[rng.choice(len(cells), min(12, len(cells)), replace=False)]
            blob = pick[:1] + np.argwhere(np.ones((3, 3), dtype=bool)) - 1
            changed = cm.set_cells(np.concatenate([pick, blob]), lethal=False)
        elif kind == 1:  # mark random cells and a small block, on and off the map
            cells = np.stack([rng.integers(-2, ny + 2, 15), rng.integers(-2, nx + 2, 15)], axis=1)
            block = cells[:1] + np.argwhere(np.ones((2, 4), dtype=bool))
            changed = cm.set_cells(np.concatenate([cells, block]), lethal=True)
        else:
            changed = cm.update(*_random_scan(rng, cm), range_max=3.0)
        n_cleared += len(cm.last_cleared)
        n_marked += len(cm.last_marked)
        if changed:
            assert len(cm.last_cleared) + len(cm.last_marked) > 0
        # Every cell whose cost went down lies in the logged decrease region, which
        # planners repair from.
        down = np.argwhere(cm.cost < before)
        if kind == 0 and len(cm.last_cleared):
            # The logged region is the cleared cells' kernel boxes, clipped to the map.
            r = int(cm._kdy.max())
            lc = cm.last_cleared
            box = (
                max(int(lc[:, 0].min()) - r, 0),
                min(int(lc[:, 0].max()) + r, ny - 1) + 1,
                max(int(lc[:, 1].min()) - r, 0),
                min(int(lc[:, 1].max()) + r, nx - 1) + 1,
            )
            assert cm.decreases[-1] == (cm.version, box)
        if len(down):
            assert len(cm.decreases) == n_dec + 1
            y0, y1, x0, x1 = cm.decreases[-1][1]
            assert np.all((down[:, 0] >= y0) & (down[:, 0] < y1))
            assert np.all((down[:, 1] >= x0) & (down[:, 1] < x1))
        if step % 10 == 9:
            fresh = _costmap(cm.lethal, params)
            np.testing.assert_array_equal(cm.dist, fresh.dist)
            np.testing.assert_array_equal(cm.cost, fresh.cost)
    fresh = _costmap(cm.lethal, params)
    np.testing.assert_array_equal(cm.dist, fresh.dist)
    np.testing.assert_array_equal(cm.cost, fresh.cost)
    _assert_equals_edt(fresh)
    assert n_cleared > 150 and n_marked > 150  # both kinds of change really happened


def test_clearing_a_tied_nearest_cell_keeps_the_other():
    """Two lethal cells at the same distance from a free cell: clearing one leaves
    the distance unchanged; clearing the other too raises it."""
    lethal = np.zeros((21, 21), dtype=bool)
    lethal[10, 6] = lethal[10, 14] = True  # cell (10, 10) is 4 cells from both
    params = (0.1, 0.5, 10.0, 0.05)
    cm = _costmap(lethal, params)
    d4 = cm.dist[10, 10]
    assert d4 == np.float32(0.2)
    cm.set_cells([[10, 6]], lethal=False)
    assert cm.dist[10, 10] == d4
    np.testing.assert_array_equal(cm.dist, _costmap(cm.lethal, params).dist)
    cm.set_cells([[10, 14]], lethal=False)
    assert np.all(cm.dist == np.inf) and np.all(cm.cost == 0.0)


# ------------------------------------------------------------------ reference planner


def test_inflated_blocked_equals_edt_threshold():
    rng = np.random.default_rng(2)
    n_cases = 0
    for shape in [(31, 47), (1, 25), (25, 1), (3, 3), (50, 50)]:
        for density in (0.0, 0.005, 0.05, 0.3, 1.0):
            occ = rng.random(shape) < density
            if density == 1.0:
                occ[:] = True
            for res in (0.05, 0.1):
                radii = [0.0, res, np.sqrt(2.0) * res, 2 * res, 0.177, 0.25, 0.5, 3.0,
                         np.nextafter(2 * res, 0.0), np.nextafter(np.sqrt(5.0) * res, 1.0),
                         rng.uniform(0, 0.6), -0.1]  # fmt: skip
                grid = Grid(data=occ.copy(), origin=(0.3, -1.2), resolution=res)
                for r in radii:
                    got = inflated_blocked(grid, r)
                    if occ.any():
                        want = ndimage.distance_transform_edt(~occ) * res <= r
                    else:
                        want = occ.copy()
                    assert got.dtype == bool and got.shape == occ.shape
                    np.testing.assert_array_equal(got, want, err_msg=f"{shape} {density} {res} {r}")
                    n_cases += 1
    assert n_cases == 5 * 5 * 2 * 12


def test_inflated_blocked_disc_on_known_grid():
    occ = np.zeros((11, 11), dtype=bool)
    occ[5, 5] = True
    grid = Grid(data=occ, origin=(0.0, 0.0), resolution=0.1)
    assert inflated_blocked(grid, 0.2).sum() == 13  # offsets with dy^2 + dx^2 <= 4
    assert inflated_blocked(grid, np.sqrt(5.0) * 0.1).sum() == 21  # ... <= 5
    assert inflated_blocked(grid, 0.0).sum() == 1


# ------------------------------------------------------------------ per-cycle helpers


def _changed_cells_numpy(cleared, marked, nx):
    lc = np.stack(np.divmod(cleared, nx), axis=1)
    lm = np.stack(np.divmod(marked, nx), axis=1)
    both = np.concatenate([lc, lm])
    if len(both) == 0:
        return lc, lm, None
    bbox = (
        int(both[:, 0].min()),
        int(both[:, 0].max()) + 1,
        int(both[:, 1].min()),
        int(both[:, 1].max()) + 1,
    )
    return lc, lm, bbox


def test_changed_cells_equals_numpy():
    rng = np.random.default_rng(9)
    for nx in (1, 7, 64):
        for nc, nm in [(0, 0), (0, 5), (4, 0), (1, 1), (30, 17)]:
            cleared = rng.integers(0, nx * 40, nc).astype(np.int64)
            marked = rng.integers(0, nx * 40, nm).astype(np.int64)
            lc, lm, bbox = _k.changed_cells(cleared, marked, nx)
            wc, wm, wbox = _changed_cells_numpy(cleared, marked, nx)
            assert lc.shape == (nc, 2) and lm.shape == (nm, 2)
            assert lc.dtype == np.int64 and lm.dtype == np.int64
            np.testing.assert_array_equal(lc, wc)
            np.testing.assert_array_equal(lm, wm)
            if wbox is None:
                assert tuple(bbox) == (0, 0, 0, 0)
            else:
                assert tuple(int(b) for b in bbox) == wbox


def test_costmap_last_cells_and_bbox_after_set_cells():
    cm = _costmap(np.zeros((20, 30), dtype=bool), PARAMS[0])
    assert cm.set_cells([[3, 29], [17, 4], [3, 29]], lethal=True)
    assert cm.last_marked.tolist() == [[3, 29], [17, 4]] and cm.last_cleared.shape == (0, 2)
    assert tuple(cm.last_bbox) == (3, 18, 4, 30)
    assert not cm.set_cells([[3, 29]], lethal=True)
    assert cm.last_bbox is None and cm.last_marked.shape == (0, 2)


def _field_at_numpy(xy, field, grid):
    iy, ix = grid.world_to_cell(xy[:, 0], xy[:, 1])
    inside = grid.inside(iy, ix)
    out = np.full(len(xy), np.inf)
    nx = grid.data.shape[1]
    out[inside] = field[iy[inside] * nx + ix[inside]]
    return out


def test_field_at_equals_world_to_cell_lookup():
    rng = np.random.default_rng(4)
    for origin, res, (ny, nx) in [((0.0, 0.0), 0.1, (12, 17)), ((-3.2, 1.7), 0.05, (40, 33))]:
        grid = Grid(data=np.zeros((ny, nx), dtype=bool), origin=origin, resolution=res)
        field = rng.random(ny * nx)
        field[rng.random(ny * nx) < 0.2] = np.inf
        w, h = nx * res, ny * res
        pts = [
            rng.uniform(
                [origin[0] - 0.5, origin[1] - 0.5],
                [origin[0] + w + 0.5, origin[1] + h + 0.5],
                (500, 2),
            )
        ]
        # Points on cell lines and the map's edges, and a hair either side of them.
        k = rng.integers(-1, max(nx, ny) + 2, (300, 2))
        lines = np.array(origin) + k * res
        pts += [lines, np.nextafter(lines, -np.inf), np.nextafter(lines, np.inf)]
        pts += [np.array([[origin[0], origin[1]], [origin[0] + w, origin[1]],
                          [origin[0], origin[1] + h], [-1e6, 0.0], [1e6, 1e6]])]  # fmt: skip
        xy = np.ascontiguousarray(np.concatenate(pts))
        got = _s.field_at(xy, field, float(origin[0]), float(origin[1]), float(res), nx, ny)
        want = _field_at_numpy(xy, field, grid)
        np.testing.assert_array_equal(got, want)
        assert np.isfinite(want).sum() > 300 and np.isinf(want).sum() > 100


def test_cost_to_go_equals_numpy_lookup_of_the_field():
    rng = np.random.default_rng(8)
    lethal = np.zeros((40, 50), dtype=bool)
    lethal[10:30, 24:26] = True
    cm = _costmap(lethal, (0.1, 0.3, 10.0, 0.1), origin=(-1.0, 0.5))
    planner = GlobalPlanner(cm, (3.55, 2.55))
    xy = rng.uniform([-1.5, 0.0], [4.5, 5.0], (400, 2))
    assert np.all(planner.cost_to_go(xy) == np.inf)  # no field before the first plan
    assert planner.plan((-0.45, 2.55)) is not None
    got = planner.cost_to_go(xy)
    want = _field_at_numpy(xy, planner._field, cm.grid)
    np.testing.assert_array_equal(got, want)
    assert np.isfinite(got).sum() > 100
    assert planner.cost_to_go([3.55, 2.55])[0] == 0.0  # the goal cell


def _path_ahead_blocked_numpy(path, pose_xy, reach, skip, cm):
    """`Navigator._path_ahead` followed by `Costmap.is_blocked`, as numpy."""
    d = np.hypot(*(path - pose_xy).T)
    i = int(np.argmin(d))
    d = d[i:]
    beyond = np.flatnonzero(d > reach)
    end = int(beyond[0]) if beyond.size else len(d)
    return cm.is_blocked(path[i : i + end][d[:end] > skip])


def _check_ahead(path, pose_xy, reach, skip, cm):
    path = np.ascontiguousarray(path, dtype=np.float64)
    got = _path_ahead_blocked(
        path, float(pose_xy[0]), float(pose_xy[1]), float(reach), float(skip), cm.cost,
        float(cm.grid.origin[0]), float(cm.grid.origin[1]), float(cm.resolution),
    )  # fmt: skip
    want = _path_ahead_blocked_numpy(path, np.asarray(pose_xy, dtype=float), reach, skip, cm)
    assert bool(got) == want, (reach, skip)
    return want


def test_path_ahead_blocked_equals_numpy_on_random_paths():
    rng = np.random.default_rng(6)
    lethal = rng.random((60, 70)) < 0.01
    cm = _costmap(lethal, (0.177, 0.5, 10.0, 0.05), origin=(-0.7, 0.2))
    ox, oy = cm.grid.origin
    outcomes = []
    for _ in range(400):
        m = int(rng.integers(1, 120))
        start = np.array([ox, oy]) + rng.uniform(0.0, [3.5, 3.0])
        heading = np.cumsum(rng.normal(0, 0.3, m)) + rng.uniform(-np.pi, np.pi)
        step = rng.uniform(0.02, 0.06)
        path = start + np.cumsum(step * np.stack([np.cos(heading), np.sin(heading)], 1), 0)
        pose = path[int(rng.integers(0, m))] + rng.normal(0, 0.1, 2)
        reach = float(rng.choice([0.3, 1.0, 3.0]))
        outcomes.append(_check_ahead(path, pose, reach, 0.354, cm))
    outcomes = np.array(outcomes)
    assert 40 < outcomes.sum() < 360  # both verdicts well represented


def test_path_ahead_blocked_ties_and_edges():
    lethal = np.zeros((20, 40), dtype=bool)
    lethal[10, 20] = True  # blocked cells: centre within 0.1 of (2.05, 1.05)
    cm = _costmap(lethal, (0.1, 0.3, 10.0, 0.1))
    line = np.stack([np.arange(0, 40) * 0.1 + 0.05, np.full(40, 1.05)], axis=1)
    pose = line[5]  # 1.5 m before the blocked cell centre
    # Reach exactly at a path point's distance, and a hair below it.
    d_block = float(np.hypot(*(line[19] - pose)))  # cell (10, 19): inscribed
    assert _check_ahead(line, pose, d_block, 0.354, cm)
    assert not _check_ahead(line, pose, np.nextafter(d_block, 0.0), 0.354, cm)
    # The skipped footprint: a blocked point at exactly `skip` is skipped.
    assert not _check_ahead(line[19:20], pose, 3.0, d_block, cm)
    assert _check_ahead(line[19:20], pose, 3.0, np.nextafter(d_block, 0.0), cm)
    # The nearest point starts the look-ahead: a blockage behind the robot is ignored.
    assert not _check_ahead(line, line[22], 0.5, 0.0, cm)
    assert _check_ahead(line, line[17], 0.5, 0.0, cm)
    # Of equally near points the first starts the look-ahead: here the one whose
    # next points lead away from the blockage.
    twice = np.concatenate([line[17:12:-1], line[17:30]])
    assert not _check_ahead(twice, line[17], 0.3, 0.0, cm)
    assert _check_ahead(twice[5:], line[17], 0.3, 0.0, cm)
    # Off the map counts as blocked, within reach only.
    off = np.array([[3.0, 1.05], [3.5, 1.05], [4.2, 1.05]])
    assert _check_ahead(off, off[0], 3.0, 0.0, cm)
    assert not _check_ahead(off, off[0], 1.0, 0.0, cm)
    assert not _check_ahead(line[:1], line[0], 3.0, 0.354, cm)  # only the robot's own point
