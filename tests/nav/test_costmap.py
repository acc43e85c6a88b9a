"""Costmap: inflation values, incremental updates equal a rebuild, marking and
clearing from synthetic scans, is_blocked and distances."""

import math

import numpy as np
import pytest
from planner_warmup import warmup

from navtuner_cli.nav.costmap import Costmap
from navtuner_cli.worlds.grid import Grid


@pytest.fixture(scope="module", autouse=True)
def _compiled():
    warmup()


def _grid(ny=20, nx=40, res=0.1, origin=(0.0, 0.0)):
    return Grid(data=np.zeros((ny, nx), dtype=bool), origin=origin, resolution=res)


def test_inflation_values_around_one_cell():
    g = _grid(30, 30)
    g.data[15, 15] = True
    cm = Costmap(g, robot_radius=0.2, inflation_radius=0.5, cost_scaling=10.0)
    assert cm.lethal[15, 15] and not np.isfinite(cm.cost[15, 15])
    assert not np.isfinite(cm.cost[15, 17])  # d = 0.2: inscribed (d <= radius)
    assert not np.isfinite(cm.cost[16, 16])  # d = 0.141
    assert cm.cost[15, 18] == pytest.approx(math.exp(-1.0), rel=1e-6)  # d = 0.3
    assert cm.cost[18, 19] == pytest.approx(math.exp(-3.0), rel=1e-6)  # d = 0.5
    assert cm.cost[16, 17] == pytest.approx(math.exp(-10 * (math.sqrt(0.05) - 0.2)), rel=1e-6)
    assert cm.cost[15, 21] == 0.0  # d = 0.6 > inflation radius
    assert cm.dist[15, 18] == pytest.approx(0.3, rel=1e-6)
    assert (~np.isfinite(cm.cost)).sum() == 13  # cells with centre distance <= 2 cells


def test_incremental_updates_equal_rebuild():
    rng = np.random.default_rng(3)
    g = _grid(60, 70, res=0.05)
    g.data[rng.random(g.shape) < 0.02] = True
    cm = Costmap(g, robot_radius=0.177, inflation_radius=0.5, cost_scaling=10.0)
    for step in range(30):
        if step % 2:
            cells = np.argwhere(cm.lethal)
            cells = cells[rng.choice(len(cells), 15, replace=False)]
            assert cm.set_cells(cells, lethal=False)
        else:
            cells = np.stack([rng.integers(0, 60, 15), rng.integers(0, 70, 15)], axis=1)
            cm.set_cells(cells, lethal=True)
    fresh = Costmap(
        Grid(data=cm.lethal.copy(), origin=g.origin, resolution=g.resolution),
        robot_radius=0.177,
        inflation_radius=0.5,
        cost_scaling=10.0,
    )
    np.testing.assert_array_equal(cm.dist, fresh.dist)
    np.testing.assert_array_equal(cm.cost, fresh.cost)
    assert len(cm.decreases) == 15  # every clearing logged a region of lower costs


def test_scan_marks_return_and_clears_phantom_wall():
    g = _grid()
    g.data[8:13, 15] = True  # a known wall that is not there
    g.data[10, 30] = True  # on the ray of a no-return reading, within range_max
    g.data[10, 36] = True  # on that ray, beyond range_max
    cm = Costmap(g, robot_radius=0.1, inflation_radius=0.3)
    pose = (0.55, 1.05, 0.0)  # cell (10, 5), facing +x
    changed = cm.update(pose, np.array([2.0]), np.array([0.0]), range_max=3.0)
    assert changed
    assert cm.last_cleared.tolist() == [[10, 15]]  # the rest of the wall is off the ray
    assert cm.last_marked.tolist() == [[10, 25]]  # return at x = 2.55
    assert cm.lethal[9, 15] and cm.lethal[10, 25]
    assert not cm.update(pose, np.array([2.0]), np.array([0.0]), range_max=3.0)
    # No return (range above range_max): clear up to range_max only.
    assert cm.update(pose, np.array([4.0]), np.array([0.0]), range_max=3.0)
    assert cm.last_cleared.tolist() == [[10, 25], [10, 30]] and cm.last_marked.size == 0
    assert cm.lethal[10, 36]
    fresh = Costmap(Grid(data=cm.lethal.copy(), origin=g.origin, resolution=0.1), 0.1, 0.3)
    np.testing.assert_array_equal(cm.cost, fresh.cost)


def test_scan_does_not_clear_cells_hit_in_the_same_scan_or_grazed():
    g = _grid()
    cm = Costmap(g, robot_radius=0.1, inflation_radius=0.3)
    pose = (0.55, 1.05, 0.0)
    # Two rays: one returns at cell (10, 20), the other passes through it further.
    ranges = np.array([1.5, 2.5])
    assert cm.update(pose, ranges, np.array([0.0, 0.0]), range_max=5.0)
    assert cm.lethal[10, 20] and cm.lethal[10, 30]
    # A ray at 40 deg crosses cell (15, 10) 0.062 m from its centre (> tolerance
    # 0.05 m: a grazed corner, kept) and cell (14, 10) 0.015 m from it (cleared).
    cm.set_cells([[15, 10], [14, 10]], lethal=True)
    assert cm.update(pose, np.array([9.0]), np.array([math.radians(40)]), range_max=1.2)
    assert cm.last_cleared.tolist() == [[14, 10]]
    assert cm.lethal[15, 10]


def test_scan_ignores_nan_close_and_off_map_readings():
    g = _grid()
    g.data[10, 8] = True
    cm = Costmap(g, robot_radius=0.1, inflation_radius=0.3)
    pose = (0.55, 1.05, 0.0)
    ranges = np.array([np.nan, 0.02, 10.0])
    angles = np.array([0.0, 0.0, np.pi])  # the last ray leaves the map at once
    assert not cm.update(pose, ranges, angles, range_max=20.0, range_min=0.05)
    assert cm.lethal[10, 8]


def test_scan_rays_follow_pose_yaw():
    g = _grid(40, 40)
    cm = Costmap(g, robot_radius=0.1, inflation_radius=0.3)
    pose = (2.05, 2.05, math.pi / 2)  # facing +y
    assert cm.update(pose, np.array([1.0, 1.0]), np.array([0.0, math.pi / 2]), range_max=3.0)
    assert sorted(cm.last_marked.tolist()) == [[20, 10], [30, 20]]  # ahead (+y), left (-x)
    assert cm.last_bbox == (20, 31, 10, 21)


def test_is_blocked_and_distance():
    g = _grid(20, 20)
    g.data[10, 10] = True
    cm = Costmap(g, robot_radius=0.15, inflation_radius=0.4)
    free_path = np.array([[0.25, 0.25], [0.55, 0.25], [0.85, 0.25]])
    assert not cm.is_blocked(free_path)
    through = np.array([[0.25, 1.05], [0.95, 1.05], [1.45, 1.05]])  # passes (10, 9)
    assert cm.is_blocked(through)
    assert not cm.is_blocked(through[::-1][:1])
    assert cm.is_blocked(np.array([[-0.1, 0.5]]))  # off the map
    start_inside = np.array([[0.95, 1.15], [0.55, 1.55], [0.25, 1.85]])
    assert cm.is_blocked(start_inside) and not cm.is_blocked(start_inside, start_index=1)
    d = cm.distance_to_obstacle(np.array([[1.05, 1.05], [1.35, 1.05], [1.25, 1.25], [1.9, 0.1]]))
    assert d[0] == 0.0
    assert d[1] == pytest.approx(0.3, rel=1e-6)
    assert d[2] == pytest.approx(math.hypot(0.2, 0.2), rel=1e-6)
    assert d[3] == np.inf  # beyond the kernel radius
    assert cm.cost_at(np.array([[1.35, 1.05]]))[0] == pytest.approx(math.exp(-10 * 0.15), 1e-6)


def test_grid_shares_live_lethal_mask():
    g = _grid()
    cm = Costmap(g, robot_radius=0.1)
    cm.set_cells([[3, 4]], lethal=True)
    assert cm.grid.data[3, 4] and not g.data[3, 4]  # the known map is not modified
    assert cm.grid.origin == g.origin and cm.grid.shape == g.shape
