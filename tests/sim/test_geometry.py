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


def _solid_rectangles_reference(walls, holes):
    """The greedy cover, one rectangle at a time on the compressed edge grid."""
    walls = np.asarray(walls, dtype=float).reshape(-1, 4)
    holes = np.asarray(holes, dtype=float).reshape(-1, 4)
    walls = walls[(walls[:, 2] > walls[:, 0]) & (walls[:, 3] > walls[:, 1])]
    if len(walls) == 0:
        return np.zeros((0, 4))
    both = np.vstack([walls, holes]).round(6)
    xs = np.unique(np.concatenate([both[:, 0], both[:, 2]]))
    ys = np.unique(np.concatenate([both[:, 1], both[:, 3]]))
    todo = np.zeros((len(ys) - 1, len(xs) - 1), dtype=bool)
    for r, value in [(r, True) for r in walls.round(6)] + [(r, False) for r in holes.round(6)]:
        if r[2] > r[0] and r[3] > r[1]:
            i0, i1 = np.searchsorted(xs, r[[0, 2]])
            j0, j1 = np.searchsorted(ys, r[[1, 3]])
            todo[j0:j1, i0:i1] = value
    out = []
    ny, nx = todo.shape
    for j in range(ny):
        i = 0
        while i < nx:
            if not todo[j, i]:
                i += 1
                continue
            i1 = i
            while i1 < nx and todo[j, i1]:
                i1 += 1
            j1 = j + 1
            while j1 < ny and todo[j1, i:i1].all():
                j1 += 1
            todo[j:j1, i:i1] = False
            out.append((xs[i], ys[j], xs[i1], ys[j1]))
            i = i1
    return np.asarray(out, dtype=float).reshape(-1, 4)


def test_solid_rectangles_equal_one_rectangle_at_a_time():
    rng = np.random.default_rng(6)
    for _ in range(300):
        k, m = int(rng.integers(0, 12)), int(rng.integers(0, 6))
        walls = rng.uniform(-3, 3, size=(k, 4))
        walls[:, 2:] = walls[:, :2] + rng.uniform(-0.3, 2, size=(k, 2))
        if rng.random() < 0.5:
            walls = np.round(walls * 2) / 2  # shared edges on a block lattice
        holes = rng.uniform(-3, 3, size=(m, 4))
        holes[:, 2:] = holes[:, :2] + rng.uniform(-0.3, 1, size=(m, 2))
        got = solid_rectangles(walls, holes)
        want = _solid_rectangles_reference(walls, holes)
        assert got.shape == want.shape and got.dtype == want.dtype
        np.testing.assert_array_equal(got, want)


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


def _box_reference(x0, y0, x1, y1, z0, z1, caps):
    v = np.array([[x0, y0, z0], [x1, y0, z0], [x1, y1, z0], [x0, y1, z0],
                  [x0, y0, z1], [x1, y0, z1], [x1, y1, z1], [x0, y1, z1]])  # fmt: skip
    f = np.array([[0, 2, 1], [0, 3, 2], [4, 5, 6], [4, 6, 7], [0, 1, 5], [0, 5, 4],
                  [1, 2, 6], [1, 6, 5], [2, 3, 7], [2, 7, 6], [3, 0, 4], [3, 4, 7]])  # fmt: skip
    return v, (f if caps else f[4:])


def _prism_reference(cx, cy, r_out, sides, z0, z1, caps):
    a = 2.0 * np.pi * np.arange(sides) / sides
    ring = np.column_stack([r_out * np.cos(a), r_out * np.sin(a)])
    v = np.vstack([np.column_stack([ring, np.full(sides, z0)]),
                   np.column_stack([ring, np.full(sides, z1)]),
                   [[0.0, 0.0, z0], [0.0, 0.0, z1]]])  # fmt: skip
    k = np.arange(sides)
    k1 = (k + 1) % sides
    f = [np.column_stack([k, k1, sides + k1]), np.column_stack([k, sides + k1, sides + k])]
    if caps:
        f += [np.column_stack([np.full(sides, 2 * sides + 1), sides + k, sides + k1]),
              np.column_stack([np.full(sides, 2 * sides), k1, k])]  # fmt: skip
    else:
        v = v[: 2 * sides]
    return v + np.array([cx, cy, 0.0]), np.vstack(f)


def _world_mesh_reference(rects, obstacles, height, tol=0.01, caps=True):
    """One solid at a time: its vertices, its triangles shifted by the vertices so far."""
    verts, faces, base = [], [], 0
    solids = [_box_reference(*r, 0.0, height, caps) for r in np.asarray(rects, float)]
    for ob in obstacles:
        h = 0.5 * ob.size
        if ob.shape == "box":
            solids.append(_box_reference(ob.x - h, ob.y - h, ob.x + h, ob.y + h, 0.0, height, caps))
        else:
            n = prism_sides(h, tol)
            solids.append(_prism_reference(ob.x, ob.y, prism_radius(h, n), n, 0.0, height, caps))
    for v, f in solids:
        verts.append(v)
        faces.append(f + base)
        base += len(v)
    if not verts:
        return np.zeros((0, 3)), np.zeros(0, dtype=np.int32)
    return np.vstack(verts), np.vstack(faces).astype(np.int32).ravel()


def test_world_mesh_equals_one_solid_at_a_time():
    rng = np.random.default_rng(4)
    types = [("cylinder_r015", 0.3), ("box_030", 0.3), ("box_015", 0.15), ("cylinder_d010", 0.1)]
    for case in range(40):
        rects = rng.uniform(-5, 5, size=(int(rng.integers(0, 8)), 4))
        rects[:, 2:] = rects[:, :2] + rng.uniform(0.01, 2.0, size=(len(rects), 2))
        obs = []
        for _ in range(int(rng.integers(0, 40))):
            t, size = types[int(rng.integers(len(types)))]
            if rng.random() < 0.2:
                size = float(rng.uniform(0.05, 3.0))  # other prism side counts
            obs.append(Obstacle(t, *rng.uniform(-6, 6, 2), size))
        for caps in (True, False):
            for height in (1.0, 1, 0.37):
                v, idx = world_mesh(rects, obs, height, caps=caps)
                v_ref, idx_ref = _world_mesh_reference(rects, obs, height, caps=caps)
                assert v.dtype == v_ref.dtype and idx.dtype == idx_ref.dtype, case
                np.testing.assert_array_equal(v, v_ref)
                np.testing.assert_array_equal(idx, idx_ref)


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
