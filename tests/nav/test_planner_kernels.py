"""Exact equivalence of the global planner's kernels with the plain algorithms they
replace, held here as references: the binary-heap Dijkstra for the first field,
one Dijkstra repair per decrease box, numpy's sum for path lengths, and the
step-by-step replan (Python glue around the kernels) for `GlobalPlanner.plan`."""

import math

import numpy as np
import pytest
from numba import njit
from planner_warmup import warmup

from navtuner_cli.nav import _numba_search as _s
from navtuner_cli.nav.costmap import Costmap
from navtuner_cli.nav.global_planner import GlobalPlanner
from navtuner_cli.worlds.grid import Grid

_DY = np.array([0, 0, 1, -1, 1, 1, -1, -1], dtype=np.int64)
_DX = np.array([1, -1, 0, 0, 1, -1, 1, -1], dtype=np.int64)
_STEP = np.array([1.0] * 4 + [math.sqrt(2.0)] * 4)


@pytest.fixture(scope="module", autouse=True)
def _compiled():
    warmup()


# ---------------------------------------------------------------- references
@njit
def _ref_edge(c, nx, ny, u, k, w, res):
    iy = u // nx
    ix = u - iy * nx
    jy = iy + _DY[k]
    jx = ix + _DX[k]
    if jy < 0 or jy >= ny or jx < 0 or jx >= nx:
        return -1, 0.0
    v = jy * nx + jx
    cv = np.float64(c[v])
    if not cv < np.inf:
        return -1, 0.0
    if k >= 4:
        if not c[iy * nx + jx] < np.inf or not c[jy * nx + ix] < np.inf:
            return -1, 0.0
    return v, _STEP[k] * res * (1.0 + w * 0.5 * (np.float64(c[u]) + cv))


@njit
def _ref_propagate(c, nx, ny, w, res, field, hk, hn, pos, size):
    while size > 0:
        u, size = _s._pop(hk, hn, pos, size)
        fu = field[u]
        for k in range(8):
            v, e = _ref_edge(c, nx, ny, u, k, w, res)
            if v < 0:
                continue
            nd = fu + e
            if nd < field[v]:
                field[v] = nd
                size = _s._push(hk, hn, pos, size, v, nd)


@njit
def _ref_dijkstra(c, nx, ny, w, res, goal, field, hk, hn, pos):
    """Dijkstra from the goal with the indexed binary heap."""
    field[:] = np.inf
    if not c[goal] < np.inf:
        return
    field[goal] = 0.0
    size = _s._push(hk, hn, pos, 0, goal, 0.0)
    _ref_propagate(c, nx, ny, w, res, field, hk, hn, pos, size)


@njit
def _ref_repair_box(c, nx, ny, w, res, field, y0, y1, x0, x1, hk, hn, pos):
    """One decrease box: raster scan of its cells, then a Dijkstra relaxation."""
    size = 0
    for iy in range(max(y0, 0), min(y1, ny)):
        for ix in range(max(x0, 0), min(x1, nx)):
            u = iy * nx + ix
            if not c[u] < np.inf:
                continue
            best = field[u]
            for k in range(8):
                v, e = _ref_edge(c, nx, ny, u, k, w, res)
                if v >= 0 and field[v] + e < best:
                    best = field[v] + e
            if best < field[u]:
                field[u] = best
                size = _s._push(hk, hn, pos, size, u, best)
    _ref_propagate(c, nx, ny, w, res, field, hk, hn, pos, size)


def _heap(n):
    return np.empty(n), np.empty(n, dtype=np.int64), np.full(n, -1, dtype=np.int64)


class _ReferencePlanner:
    """`GlobalPlanner.plan` step by step: field sync (boxes repaired one by one),
    seeds, A*, escape prefix and the path in numpy."""

    def __init__(self, cm, goal_xy):
        self.cm = cm
        ny, nx = cm.cost.shape
        self.escape_cells = max(1, int(np.ceil(2.0 * cm.robot_radius / cm.resolution)))
        n = ny * nx
        self.field = np.full(n, np.inf)
        self.g, self.parent = np.zeros(n), np.full(n, -1, dtype=np.int64)
        self.stamp, self.epoch = np.zeros(n, dtype=np.int64), 0
        self.hk, self.hn, self.pos = _heap(n)
        self.closed = np.empty(n, dtype=np.int64)
        self.version, self.index = -1, 0
        self.builds = self.repairs = self.last_expanded = 0
        self.goal_xy = (float(goal_xy[0]), float(goal_xy[1]))
        gy, gx = cm.grid.world_to_cell(*self.goal_xy)
        self.goal_cell = (int(gy), int(gx))

    def plan(self, start_xy):
        cm = self.cm
        ny, nx = cm.cost.shape
        c = cm.cost.reshape(-1)
        res, w = cm.resolution, 4.0
        gy, gx = self.goal_cell
        sy, sx = (int(v) for v in cm.grid.world_to_cell(float(start_xy[0]), float(start_xy[1])))
        if not (0 <= gy < ny and 0 <= gx < nx) or not (0 <= sy < ny and 0 <= sx < nx):
            return None
        goal = gy * nx + gx
        if not np.isfinite(c[goal]):
            self.last_expanded = 0
            return None
        heap = (self.hk, self.hn, self.pos)
        if self.version < 0 or self.field[goal] != 0.0:
            _ref_dijkstra(c, nx, ny, w, res, goal, self.field, *heap)
            self.builds += 1
        elif cm.version != self.version:
            for version, (y0, y1, x0, x1) in cm.decreases[self.index :]:
                if version > self.version:
                    _ref_repair_box(
                        c, nx, ny, w, res, self.field, y0 - 1, y1 + 1, x0 - 1, x1 + 1, *heap
                    )
                    self.repairs += 1
        self.version, self.index = cm.version, len(cm.decreases)
        start = sy * nx + sx
        escape = None
        if np.isfinite(c[start]):
            seeds, seed_g = np.array([start]), np.zeros(1)
        else:
            seeds, seed_g, wparent, wcell = _s.escape_seeds(
                c, cm.lethal.reshape(-1), nx, ny, w, res, start, self.escape_cells
            )
            escape = (wparent, wcell)
            if seeds.size == 0:
                self.last_expanded = 0
                return None
        self.epoch += 1
        total, expanded = _s.astar(
            c, nx, ny, w, res, goal, seeds, seed_g, self.field, True, self.g, self.parent,
            self.stamp, self.epoch, self.hk, self.hn, self.pos, self.closed,
        )  # fmt: skip
        self.last_expanded = expanded
        if not np.isfinite(total):
            return None
        cells = _s.extract_path(self.parent, goal, nx)
        if escape is not None:
            wparent, wcell = escape
            i = int(np.flatnonzero(wcell == cells[0, 0] * nx + cells[0, 1])[0])
            chain = []
            i = int(wparent[i])
            while i >= 0:
                chain.append(int(wcell[i]))
                i = int(wparent[i])
            if chain:
                pre = np.stack(np.divmod(np.asarray(chain[::-1], dtype=np.int64), nx), axis=1)
                cells = np.concatenate([pre, cells])
        xs, ys = cm.grid.cell_to_world(cells[:, 0], cells[:, 1])
        path = np.stack([xs, ys], axis=1)
        path[0] = (float(start_xy[0]), float(start_xy[1]))
        path[-1] = self.goal_xy
        length = float(np.hypot(*np.diff(path, axis=0).T).sum()) if len(path) > 1 else 0.0
        return path, float(total), length, cells, expanded


# ---------------------------------------------------------------- the first field
def _random_costs(rng, ny, nx, blocked):
    c = (rng.random((ny, nx)) * rng.choice([0.0, 1.0], size=(ny, nx))).astype(np.float32)
    c[rng.random((ny, nx)) < blocked] = np.inf
    return c


@pytest.mark.parametrize("seed", range(10))
def test_bucket_field_equals_heap_dijkstra(seed):
    rng = np.random.default_rng(seed)
    for blocked in (0.0, 0.15, 0.35):
        for w, res in ((4.0, 0.05), (0.0, 0.1), (10.0, 1.0), (2.5, 0.037)):
            ny, nx = rng.integers(1, 70, size=2)
            c = _random_costs(rng, ny, nx, blocked)
            goal = int(rng.integers(ny * nx))
            want = np.empty(ny * nx)
            _ref_dijkstra(c.reshape(-1), nx, ny, w, res, goal, want, *_heap(ny * nx))
            got = np.full(ny * nx, -5.0)
            hk, hn, pos = _heap(ny * nx)
            _s.dijkstra_field(c.reshape(-1), nx, ny, w, res, goal, got, hn, pos)
            np.testing.assert_array_equal(got, want)
            assert (pos == -1).all()


def test_bucket_field_equals_heap_dijkstra_on_a_costmap():
    rng = np.random.default_rng(3)
    occ = rng.random((160, 200)) < 0.004
    occ[0, :] = occ[-1, :] = occ[:, 0] = occ[:, -1] = True
    occ[40:120, 100:103] = True
    cm = Costmap(Grid(data=occ, origin=(0.0, 0.0), resolution=0.05), robot_radius=0.177)
    ny, nx = cm.cost.shape
    c = cm.cost.reshape(-1)
    for goal in np.flatnonzero(np.isfinite(c))[rng.choice(np.isfinite(c).sum(), 3)]:
        want = np.empty(ny * nx)
        _ref_dijkstra(c, nx, ny, 4.0, 0.05, int(goal), want, *_heap(ny * nx))
        got = np.empty(ny * nx)
        _s.dijkstra_field(c, nx, ny, 4.0, 0.05, int(goal), got, *_heap(ny * nx)[1:])
        np.testing.assert_array_equal(got, want)
        assert np.isfinite(got).sum() > ny * nx // 4


# ---------------------------------------------------------------- decrease repair
@pytest.mark.parametrize("seed", range(12))
def test_merged_repair_equals_one_box_at_a_time(seed):
    """Any starting field (here random, with unreached cells, or a Dijkstra field
    raised at random cells like Adaptive A* does) and overlapping boxes."""
    rng = np.random.default_rng(50 + seed)
    ny, nx = rng.integers(5, 60, size=2)
    c = _random_costs(rng, ny, nx, 0.2).reshape(-1)
    n = ny * nx
    if seed % 2:
        f0 = rng.random(n) * 20.0
        f0[rng.random(n) < 0.1] = np.inf
    else:
        f0 = np.empty(n)
        _ref_dijkstra(c, nx, ny, 4.0, 0.1, int(rng.integers(n)), f0, *_heap(n))
        up = rng.random(n) < 0.3
        f0[up] += rng.random(up.sum()) * 0.5
    k = int(rng.integers(1, 7))
    y0 = rng.integers(-2, ny, k)
    x0 = rng.integers(-2, nx, k)
    boxes = np.stack([y0, y0 + rng.integers(0, 15, k), x0, x0 + rng.integers(0, 15, k)], 1)
    want = f0.copy()
    heap = _heap(n)
    for y_0, y_1, x_0, x_1 in boxes:
        _ref_repair_box(c, nx, ny, 4.0, 0.1, want, y_0, y_1, x_0, x_1, *heap)
    got = f0.copy()
    hk, hn, pos = _heap(n)
    _s.repair_field(c, nx, ny, 4.0, 0.1, got, boxes.astype(np.int64), hk, hn, pos)
    np.testing.assert_array_equal(got, want)
    assert (pos == -1).all()


# ---------------------------------------------------------------- path length
def test_pairwise_sum_equals_numpy_sum():
    rng = np.random.default_rng(7)
    for n in [*range(300), 511, 512, 513, 1000, 1024, 1031, 4097, 20000]:
        a = rng.random(n) * rng.choice([1e-3, 0.07, 1.0, 1e6])
        assert _s._pairwise_sum(a) == a.sum(), n


# ---------------------------------------------------------------- whole replans
def _world(rng, ny=60, nx=70, res=0.1):
    occ = np.zeros((ny, nx), dtype=bool)
    occ[0, :] = occ[-1, :] = occ[:, 0] = occ[:, -1] = True
    for _ in range(14):
        y, x = rng.integers(1, ny - 3), rng.integers(1, nx - 3)
        occ[y : y + rng.integers(1, 9), x : x + rng.integers(1, 4)] = True
    return Grid(data=occ, origin=(-1.3, 0.7), resolution=res)


@pytest.mark.parametrize("seed", range(8))
def test_plan_equals_step_by_step_reference(seed):
    """Marks and clears (several decrease boxes between replans), starts in free,
    inscribed and off-map cells, a goal that gets walled in and one that is blocked:
    every plan, the field and the counters equal the step-by-step replan's."""
    rng = np.random.default_rng(300 + seed)
    grid = _world(rng)
    cm = Costmap(grid, robot_radius=0.15, inflation_radius=0.4, cost_scaling=8.0)
    ny, nx = cm.cost.shape
    free = np.argwhere(np.isfinite(cm.cost))
    gy, gx = free[rng.integers(len(free))]
    goal_xy = np.array(grid.cell_to_world(gy, gx)) + rng.uniform(-0.05, 0.05, 2)
    new, ref = GlobalPlanner(cm, goal_xy), _ReferencePlanner(cm, goal_xy)
    plans = 0
    for step in range(40):
        for _ in range(int(rng.integers(0, 4))):
            if rng.random() < 0.5:
                cells = np.stack([rng.integers(1, ny - 1, 5), rng.integers(1, nx - 1, 5)], 1)
                cm.set_cells(cells, lethal=True)
            else:
                inner = np.argwhere(cm.lethal[1:-1, 1:-1]) + 1
                pick = inner[rng.choice(len(inner), min(len(inner), 6), replace=False)]
                cm.set_cells(pick, lethal=False)
        if step == 20:  # wall the goal in: failed searches, then a rebuild
            cm.set_cells([[gy + dy, gx + dx] for dy in (-3, 3) for dx in range(-3, 4)], True)
            cm.set_cells([[gy + dy, gx + dx] for dx in (-3, 3) for dy in range(-3, 4)], True)
        kind = rng.random()
        if kind < 0.1:
            start = rng.uniform(-3.0, 9.0, 2)  # often off the map
        elif kind < 0.4:
            blocked = np.argwhere(~np.isfinite(cm.cost) & ~cm.lethal)  # inscribed: escape
            sy, sx = blocked[rng.integers(len(blocked))]
            start = np.array(grid.cell_to_world(sy, sx)) + rng.uniform(-0.05, 0.05, 2)
        else:
            sy, sx = free[rng.integers(len(free))]
            start = np.array(grid.cell_to_world(sy, sx)) + rng.uniform(-0.05, 0.05, 2)
        got, want = new.plan(start), ref.plan(start)
        assert (got is None) == (want is None), step
        if got is not None:
            path, cost, length, cells, expanded = want
            assert got.path.dtype == path.dtype and np.array_equal(got.path, path)
            assert got.cells.dtype == cells.dtype and np.array_equal(got.cells, cells)
            assert got.cost == cost and got.length == length and got.expanded == expanded
            assert type(got.cost) is float and type(got.length) is float
            plans += 1
        np.testing.assert_array_equal(new._field, ref.field)
        assert new.last_expanded == ref.last_expanded
        assert (new.field_builds, new.field_repairs) == (ref.builds, ref.repairs)
        assert new._buf.epoch == ref.epoch
    assert plans >= 10 and ref.repairs >= 5
