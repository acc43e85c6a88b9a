"""Static-world geometry: rectangle merging, prisms, mesh, clearance bound."""

import math

import numpy as np
import pytest

from navtuner_cli.sim.geometry import (
    ClearanceMap,
    inside_footprints,
    prism_error,
    prism_radius,
    prism_sides,
    solid_rectangles,
    world_mesh,
)
from navtuner_cli.worlds.base import Obstacle


def blocks(cells, b=0.5):
    return np.array([[i * b, j * b, (i + 1) * b, (j + 1) * b] for i, j in cells], float)


def raster_area(rects, res=0.05, extent=5.0):
    """Covered area of a union of rectangles, by sampling cell centres."""
    c = (np.arange(int(extent / res)) + 0.5) * res
    x, y = np.meshgrid(c, c)
    cov = np.zeros_like(x, dtype=bool)
    for r in rects:
        cov |= (x > r[0]) & (x < r[2]) & (y > r[1]) & (y < r[3])
    return cov.sum() * res * res


def test_row_of_blocks_merges_into_one_rectangle():
    out = solid_rectangles(blocks([(i, 0) for i in range(6)]))
    np.testing.assert_allclose(out, [[0.0, 0.0, 3.0, 0.5]])


def test_l_shape_gives_two_disjoint_rectangles_of_the_same_area():
    cells = [(i, 0) for i in range(4)] + [(0, j) for j in range(1, 5)]
    out = solid_rectangles(blocks(cells))
    assert len(out) == 2
    area = np.prod(out[:, 2:] - out[:, :2], axis=1).sum()
    assert area == pytest.approx(len(cells) * 0.25)
    assert raster_area(out) == pytest.approx(area)  # no overlap


def test_holes_are_subtracted_from_merged_walls():
    wall = np.array([[0.0, 0.0, 2.5, 0.5]])  # 5 blocks as one rectangle
    hole = blocks([(2, 0)])  # the middle block
    out = solid_rectangles(wall, hole)
    np.testing.assert_allclose(sorted(out.tolist()), [[0.0, 0.0, 1.0, 0.5], [1.5, 0.0, 2.5, 0.5]])


def test_empty_and_fully_holed_walls():
    assert solid_rectangles(np.zeros((0, 4))).shape == (0, 4)
    assert solid_rectangles(blocks([(0, 0)]), blocks([(0, 0)])).shape == (0, 4)


@pytest.mark.parametrize("r", [0.05, 0.15, 1.0])
def test_prism_error_within_tolerance(r):
    n = prism_sides(r, tol=0.01)
    assert n >= 8
    assert prism_error(r, n) <= 0.01
    R = prism_radius(r, n)
    # Balanced: vertices outside and edge midpoints inside by the same amount.
    assert R - r == pytest.approx(r - R * math.cos(math.pi / n))


def test_prism_sides_grow_for_large_cylinders():
    assert prism_sides(0.15) == 8  # 5.9 mm error
    assert prism_sides(2.0) > 8


def test_world_mesh_counts():
    rects = np.array([[0, 0, 1, 1], [2, 0, 3, 1]], float)
    obs = [Obstacle("cylinder_r015", 5, 5, 0.3), Obstacle("box_030", 7, 7, 0.3)]
    v, idx = world_mesh(rects, obs, 1.0)
    n = prism_sides(0.15)
    assert len(idx) == 3 * (3 * 12 + 4 * n)
    assert idx.max() < len(v)
    v2, idx2 = world_mesh(rects, obs, 1.0, caps=False)
    assert len(idx2) == 3 * (3 * 8 + 2 * n)
    assert v[:, 2].min() == 0.0 and v[:, 2].max() == 1.0


def true_distance(px, py, rects, circles):
    """Exact distance from points to rectangles and circles (0 inside)."""
    d = np.full(px.shape, np.inf)
    for r in rects:
        dx = np.maximum(np.maximum(r[0] - px, px - r[2]), 0)
        dy = np.maximum(np.maximum(r[1] - py, py - r[3]), 0)
        d = np.minimum(d, np.hypot(dx, dy))
    for cx, cy, rr in circles:
        d = np.minimum(d, np.maximum(np.hypot(px - cx, py - cy) - rr, 0))
    return d


def test_clearance_bound_is_a_lower_bound_and_tight():
    rng = np.random.default_rng(3)
    rects = np.array([[-5, -5, 5, -4.8], [-1.03, 0.31, 2.17, 0.77]])
    obs = [Obstacle("cylinder_r015", *rng.uniform(-4, 4, 2), 0.3) for _ in range(20)]
    obs += [Obstacle("box_015", *rng.uniform(-4, 4, 2), 0.15) for _ in range(10)]
    cm = ClearanceMap(rects, obs, (-5, -5, 5, 5), resolution=0.05)
    all_rects = list(rects) + [
        (o.x - o.size / 2, o.y - o.size / 2, o.x + o.size / 2, o.y + o.size / 2)
        for o in obs
        if o.shape == "box"
    ]
    # Against the circumscribed circle of each prism: a stricter test than the prism.
    circles = [(o.x, o.y, prism_radius(0.15, prism_sides(0.15))) for o in obs if o.shape != "box"]
    px, py = rng.uniform(-5.5, 5.5, (2, 20000))
    d = true_distance(px, py, all_rects, circles)
    b = np.array([cm.at(x, y) for x, y in zip(px, py, strict=True)])
    assert np.all(b <= d + 1e-9)
    inner = (np.abs(px) < 5.9) & (np.abs(py) < 5.9)
    # Loss: sqrt(2) * res from the bound itself, up to sqrt(2) * res more from
    # conservative rasterisation.
    assert np.all(d[inner] - b[inner] <= 2 * math.sqrt(2) * 0.05 + 1e-9)
    assert np.mean(d[inner] - b[inner]) < 0.1
    assert cm.at(100.0, 0.0) == 0.0  # outside the map: no claim


def test_inside_footprints():
    rects = np.array([[0, 0, 1, 1]], float)
    obs = [Obstacle("cylinder_r015", 3, 3, 0.3), Obstacle("box_030", 5, 5, 0.3)]
    assert inside_footprints(0.5, 0.5, rects, obs)
    assert inside_footprints(3.1, 3.0, rects, obs)
    assert inside_footprints(5.14, 4.86, rects, obs)
    assert not inside_footprints(2.0, 2.0, rects, obs)
    assert not inside_footprints(3.2, 3.0, rects, obs)
