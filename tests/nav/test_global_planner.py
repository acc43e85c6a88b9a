"""Global planner: exact costs on hand-made grids, optimality against an independent
Dijkstra (scipy.sparse.csgraph) on random grids, incremental replanning, edge cases."""

import math

import numpy as np
import pytest
from planner_warmup import warmup
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import dijkstra

from navtuner_cli.nav.costmap import Costmap
from navtuner_cli.nav.global_planner import GlobalPlanner, grid_shortest_path
from navtuner_cli.worlds.grid import Grid

S2 = math.sqrt(2.0)


@pytest.fixture(scope="module", autouse=True)
def _compiled():
    warmup()


def reference_costs(c, start, res=1.0, w=4.0):
    """Costs from `start` to every cell with the planner's move model, by scipy."""
    c = np.asarray(c, dtype=np.float64)
    ny, nx = c.shape
    idx = np.arange(ny * nx).reshape(ny, nx)
    ok = np.isfinite(c)
    rows, cols, vals = [], [], []
    for dy, dx in ((0, 1), (1, 0), (1, 1), (1, -1)):
        ys = slice(0, ny - dy)
        yd = slice(dy, ny)
        xs = slice(max(0, -dx), nx - max(0, dx))
        xd = slice(max(0, dx), nx - max(0, -dx))
        valid = ok[ys, xs] & ok[yd, xd]
        if dy and dx:  # no corner cutting: both orthogonal cells must be traversable
            valid &= ok[ys, xd] & ok[yd, xs]
        step = S2 if dy and dx else 1.0
        cost = step * res * (1 + w * 0.5 * (c[ys, xs] + c[yd, xd]))
        rows.append(idx[ys, xs][valid])
        cols.append(idx[yd, xd][valid])
        vals.append(cost[valid])
    g = coo_matrix(
        (np.concatenate(vals), (np.concatenate(rows), np.concatenate(cols))),
        shape=(ny * nx, ny * nx),
    ).tocsr()
    return dijkstra(g, directed=False, indices=start[0] * nx + start[1]).reshape(ny, nx)


def path_cost(c, cells, res=1.0, w=4.0):
    """Recompute a cell path's cost move by move, checking each move is legal."""
    c = np.asarray(c, dtype=np.float64)
    total = 0.0
    for (ay, ax), (by, bx) in zip(cells[:-1], cells[1:], strict=True):
        dy, dx = by - ay, bx - ax
        assert max(abs(dy), abs(dx)) == 1
        assert np.isfinite(c[ay, ax]) and np.isfinite(c[by, bx])
        if dy and dx:
            assert np.isfinite(c[ay, bx]) and np.isfinite(c[by, ax]), "corner cut"
        total += (S2 if dy and dx else 1.0) * res * (1 + w * 0.5 * (c[ay, ax] + c[by, bx]))
    return total


def test_straight_line_exact():
    c = np.zeros((5, 10), dtype=np.float32)
    cells, cost = grid_shortest_path(c, (2, 1), (2, 8), resolution=0.1)
    assert cost == pytest.approx(0.7, abs=1e-12)
    assert cells.tolist() == [[2, ix] for ix in range(1, 9)]


def test_diagonal_exact():
    c = np.zeros((8, 8), dtype=np.float32)
    cells, cost = grid_shortest_path(c, (0, 0), (5, 5), resolution=0.05)
    assert cost == pytest.approx(5 * S2 * 0.05, abs=1e-12)
    assert len(cells) == 6


def test_detour_around_wall_no_corner_cutting():
    c = np.zeros((7, 7), dtype=np.float32)
    c[0:5, 3] = np.inf  # wall in column 3, open only in rows 5 and 6
    cells, cost = grid_shortest_path(c, (0, 0), (0, 6), resolution=1.0, cost_weight=0.0)
    # Up to (5, 2) (3 straight + 2 diagonal), two straight moves past the wall end
    # (the diagonals (4,2)->(5,3) and (5,3)->(4,4) would cut the wall's corner), down.
    assert cost == pytest.approx(2 * (3 + 2 * S2) + 2, abs=1e-12)
    assert path_cost(c, cells, w=0.0) == pytest.approx(cost, abs=1e-12)
    assert [5, 3] in cells.tolist()


def test_cost_aware_choice_avoids_expensive_cells():
    c = np.zeros((5, 11), dtype=np.float32)
    c[1:4, 2:9] = 1.0  # an expensive band across the straight route
    cells, cost = grid_shortest_path(c, (2, 0), (2, 10), resolution=1.0, cost_weight=4.0)
    assert cost == pytest.approx(6 + 4 * S2, abs=1e-12)  # around, through row 0 or 4
    assert np.all(c[cells[:, 0], cells[:, 1]] == 0)
    _, cost0 = grid_shortest_path(c, (2, 0), (2, 10), resolution=1.0, cost_weight=0.0)
    assert cost0 == pytest.approx(10.0, abs=1e-12)  # without cost weight: straight


@pytest.mark.parametrize("seed", range(12))
def test_optimal_against_reference_dijkstra(seed):
    rng = np.random.default_rng(seed)
    ny, nx = rng.integers(15, 40, size=2)
    c = rng.random((ny, nx)).astype(np.float32) * rng.choice([0.0, 1.0], size=(ny, nx))
    c[rng.random((ny, nx)) < 0.3] = np.inf
    free = np.argwhere(np.isfinite(c))
    s, t = free[rng.choice(len(free), 2, replace=False)]
    ref = reference_costs(c, s, res=0.05, w=4.0)[t[0], t[1]]
    found = grid_shortest_path(c, s, t, resolution=0.05, cost_weight=4.0)
    if not np.isfinite(ref):
        assert found is None
        return
    cells, cost = found
    assert cost == pytest.approx(ref, rel=1e-9)
    assert path_cost(c, cells, res=0.05) == pytest.approx(cost, rel=1e-9)
    assert cells[0].tolist() == s.tolist() and cells[-1].tolist() == t.tolist()


def test_unreachable_goal_is_none():
    c = np.zeros((9, 9), dtype=np.float32)
    c[3:6, 3:6] = np.inf
    c[4, 4] = 0.0  # a free cell walled in
    assert grid_shortest_path(c, (0, 0), (4, 4)) is None
    assert grid_shortest_path(c, (0, 0), (3, 3)) is None  # goal impassable


def _random_world(rng, ny=50, nx=60, res=0.1):
    occ = np.zeros((ny, nx), dtype=bool)
    occ[0, :] = occ[-1, :] = occ[:, 0] = occ[:, -1] = True
    for _ in range(12):
        y, x = rng.integers(1, ny - 3), rng.integers(1, nx - 3)
        occ[y : y + rng.integers(1, 8), x : x + rng.integers(1, 4)] = True
    return Grid(data=occ, origin=(-1.0, 2.0), resolution=res)


@pytest.mark.parametrize("seed", range(4))
def test_incremental_replans_stay_optimal(seed):
    """Marking and clearing between replans (heuristic field raised by adaptive
    updates, repaired on decreases) must not cost optimality."""
    rng = np.random.default_rng(100 + seed)
    grid = _random_world(rng)
    cm = Costmap(grid, robot_radius=0.15, inflation_radius=0.4, cost_scaling=8.0)
    free = np.argwhere(np.isfinite(cm.cost))
    gy, gx = free[rng.integers(len(free))]
    goal_xy = grid.cell_to_world(gy, gx)
    planner = GlobalPlanner(cm, goal_xy)
    for step in range(25):
        if step % 3:
            cells = np.stack([rng.integers(1, 49, 6), rng.integers(1, 59, 6)], axis=1)
            assert cm.set_cells(cells, lethal=True)
        elif step:
            inner = np.argwhere(cm.lethal[1:-1, 1:-1]) + 1
            assert cm.set_cells(inner[rng.choice(len(inner), 5, replace=False)], lethal=False)
        free = np.argwhere(np.isfinite(cm.cost))
        sy, sx = free[rng.integers(len(free))]
        plan = planner.plan(grid.cell_to_world(sy, sx))
        ref = reference_costs(cm.cost, (sy, sx), res=0.1)[gy, gx]
        if not np.isfinite(ref):
            assert plan is None
            continue
        assert plan is not None
        assert plan.cost == pytest.approx(ref, rel=1e-9)
        assert path_cost(cm.cost, plan.cells, res=0.1) == pytest.approx(plan.cost, rel=1e-9)
    assert planner.field_repairs >= 1  # clearing exercised the decrease repair


def test_planner_path_endpoints_and_length():
    occ = np.zeros((30, 30), dtype=bool)
    grid = Grid(data=occ, origin=(0.0, 0.0), resolution=0.1)
    cm = Costmap(grid, robot_radius=0.15)
    planner = GlobalPlanner(cm, (2.52, 0.51))
    plan = planner.plan((0.51, 0.53))
    assert plan.path[0].tolist() == [0.51, 0.53]
    assert plan.path[-1].tolist() == [2.52, 0.51]
    assert plan.cost == pytest.approx(2.0, abs=1e-12)  # 20 straight moves, no costs
    assert plan.length == pytest.approx(np.hypot(*np.diff(plan.path, axis=0).T).sum())
    # The second plan from the same start reuses the field: it expands only the path.
    again = planner.plan((0.51, 0.53))
    assert again.cost == plan.cost and again.expanded == len(again.cells)


def test_planner_unreachable_then_opened():
    occ = np.zeros((20, 20), dtype=bool)
    occ[10, :] = True  # a wall across the map
    grid = Grid(data=occ, origin=(0.0, 0.0), resolution=0.1)
    cm = Costmap(grid, robot_radius=0.1, inflation_radius=0.2)
    planner = GlobalPlanner(cm, (1.05, 1.75))
    assert planner.plan((1.05, 0.25)) is None
    assert planner.plan((1.05, 0.35)) is None  # the failed search's cells stay dead ends
    cm.set_cells([[10, 4], [10, 5], [10, 6]], lethal=False)  # a gap opens
    plan = planner.plan((1.05, 0.25))
    assert plan is not None
    ref = reference_costs(cm.cost, (2, 10), res=0.1)[17, 10]
    assert plan.cost == pytest.approx(ref, rel=1e-9)


def test_goal_on_obstacle_is_none():
    occ = np.zeros((20, 20), dtype=bool)
    occ[15, 15] = True
    cm = Costmap(Grid(data=occ, origin=(0.0, 0.0), resolution=0.1), robot_radius=0.15)
    assert GlobalPlanner(cm, (1.55, 1.45)).plan((0.25, 0.25)) is None  # goal inscribed


def test_start_in_inscribed_cell_escapes():
    occ = np.zeros((20, 20), dtype=bool)
    occ[10, 8:12] = True
    cm = Costmap(Grid(data=occ, origin=(0.0, 0.0), resolution=0.1), robot_radius=0.15)
    start = (1.05, 0.95)  # cell (9, 10): right next to the obstacle, inscribed
    assert not np.isfinite(cm.cost[9, 10])
    plan = GlobalPlanner(cm, (1.05, 0.25)).plan(start)
    assert plan is not None
    assert plan.cells[0].tolist() == [9, 10]
    assert not cm.lethal[plan.cells[:, 0], plan.cells[:, 1]].any()
    # Escape: one straight move out of the inscribed ring, priced at cell cost 1 on
    # the start side, then 6 moves straight down to the goal cell (2, 10).
    c8 = float(cm.cost[8, 10])
    expected = 0.1 * (1 + 4.0 * 0.5 * (1.0 + c8))
    expected += sum(
        0.1 * (1 + 2.0 * (float(cm.cost[y, 10]) + float(cm.cost[y - 1, 10])))
        for y in range(8, 2, -1)
    )
    assert plan.cost == pytest.approx(expected, rel=1e-9)
    assert plan.path[0].tolist() == list(start)


def test_start_enclosed_by_inscribed_cells_is_none():
    occ = np.zeros((30, 30), dtype=bool)
    occ[10:20, 10] = occ[10:20, 19] = occ[10, 10:20] = occ[19, 10:20] = True
    cm = Costmap(Grid(data=occ, origin=(0.0, 0.0), resolution=0.1), robot_radius=0.15)
    assert GlobalPlanner(cm, (0.25, 0.25)).plan((1.45, 1.45)) is None
