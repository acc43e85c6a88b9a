"""Reference path: l_min on a hand-computed grid, unreachable goals, distance_to_path."""

import math

import numpy as np
import pytest
from planner_warmup import warmup

from navtuner_cli.nav.reference import distance_to_path, inflated_blocked, reference_path
from navtuner_cli.worlds.grid import Grid

S2 = math.sqrt(2.0)


@pytest.fixture(scope="module", autouse=True)
def _compiled():
    warmup()


def _wall_grid():
    occ = np.zeros((30, 30), dtype=bool)
    occ[0:20, 15] = True  # a wall from the bottom edge up to row 19
    return Grid(data=occ, origin=(-1.0, -2.0), resolution=0.1)


def test_inflation_by_robot_radius():
    blocked = inflated_blocked(_wall_grid(), robot_radius=0.15)
    # Centres within 0.15 m: one cell either side, plus the row above the wall end
    # (diagonals at 0.141 m); two cells away (0.2 m) stay free.
    assert blocked[0:21, 14:17].all()
    assert not blocked[21, :].any() and not blocked[:, 13].any() and not blocked[:, 17].any()


def test_l_min_around_inflated_wall():
    g = _wall_grid()
    start = g.cell_to_world(5, 5)
    goal = g.cell_to_world(5, 25)
    path, l_min = reference_path(g, start, goal, robot_radius=0.15)
    # Cross the inflated wall (columns 14..16, rows 0..20) in row 21: (5,5) -> (21,13)
    # is 8 diagonal + 8 straight moves, then 4 straight to (21,17), then back down
    # symmetrically; diagonals into or out of row 21 would cut the inflated corner.
    assert l_min == pytest.approx(0.1 * (20 + 16 * S2), abs=1e-9)
    assert np.allclose(path[0], start) and np.allclose(path[-1], goal)
    assert np.hypot(*np.diff(path, axis=0).T).sum() == pytest.approx(l_min, abs=1e-9)
    iy, ix = g.world_to_cell(path[:, 0], path[:, 1])
    assert not inflated_blocked(g, 0.15)[iy, ix].any()


def test_l_min_straight_line():
    g = Grid(data=np.zeros((10, 40), dtype=bool), origin=(0.0, 0.0), resolution=0.05)
    _, l_min = reference_path(g, (0.1, 0.2), (1.6, 0.2), robot_radius=0.177)
    assert l_min == pytest.approx(1.5, abs=1e-12)  # cells 2 -> 32, 30 moves of 0.05 m


def test_unreachable_returns_empty_and_nan():
    occ = np.zeros((20, 20), dtype=bool)
    occ[:, 10] = True
    g = Grid(data=occ, origin=(0.0, 0.0), resolution=0.1)
    path, l_min = reference_path(g, (0.25, 1.0), (1.75, 1.0), robot_radius=0.1)
    assert path.shape == (0, 2) and math.isnan(l_min)
    path, l_min = reference_path(g, (0.25, 1.0), (1.05, 1.0), robot_radius=0.1)  # goal on wall
    assert path.shape == (0, 2) and math.isnan(l_min)


def test_distance_to_path_values():
    path = np.array([[0.0, 0.0], [1.0, 0.0], [1.0, 0.0], [1.0, 1.0]])  # with a repeated point
    pts = np.array([[0.5, 0.5], [2.0, 2.0], [-1.0, 0.0], [0.5, -0.2], [1.0, 0.5], [0.9, 0.3]])
    d = distance_to_path(pts, path)
    assert d == pytest.approx([0.5, S2, 1.0, 0.2, 0.0, 0.1])
    assert distance_to_path([3.0, 4.0], [[0.0, 0.0]]) == pytest.approx([5.0])
    assert np.isinf(distance_to_path([[0.0, 0.0]], np.empty((0, 2)))).all()


def test_distance_to_path_matches_dense_sampling():
    rng = np.random.default_rng(7)
    path = np.cumsum(rng.normal(size=(30, 2)), axis=0)
    pts = rng.uniform(-5, 5, size=(200, 2))
    t = np.linspace(0.0, 1.0, 2001)[:, None, None]
    dense = (path[:-1][None] + t * (path[1:] - path[:-1])[None]).reshape(-1, 2)
    brute = np.sqrt(((pts[:, None] - dense[None]) ** 2).sum(-1)).min(1)
    d = distance_to_path(pts, path)
    assert np.all(d <= brute + 1e-12) and np.allclose(d, brute, atol=2e-3)
