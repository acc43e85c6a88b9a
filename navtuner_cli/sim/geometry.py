"""Static-world geometry for the simulator, in numpy and numba (no pybullet).

Owns the step from a `World` (known-map walls, removed wall blocks, obstacles)
to what the physics engine and the contact shortcut need:

- `solid_rectangles`: true wall rectangles = walls minus holes, with adjacent
  blocks merged into as few rectangles as the greedy sweep finds;
- `prism_sides` / `prism_radius`: the polygon that stands in for a cylinder;
- `world_mesh`: one triangle soup of every wall and obstacle, the single
  concave mesh that pybullet ray casts against;
- `ClearanceMap`: a conservative lower bound of the distance from any point to
  that mesh, so the per-step contact query can be skipped far from everything.
"""

from __future__ import annotations

import functools
import math
from collections.abc import Iterable, Sequence

import numpy as np
from numba import njit

from navtuner_cli.worlds.base import Obstacle

_COORD_DECIMALS = 6  # coordinates equal to 1 um are one grid line when merging
_FAR = 2.0**52  # "no solid cell" in the squared distance transform


def _as_rects(rects) -> np.ndarray:
    if rects is None:
        return np.zeros((0, 4))
    arr = np.asarray(rects, dtype=float)
    if arr.size == 0:
        return np.zeros((0, 4))
    return arr.reshape(-1, 4)


def solid_rectangles(walls, holes=None) -> np.ndarray:
    """(M, 4) disjoint rectangles xmin, ymin, xmax, ymax covering walls minus holes.

    Works on the grid of all distinct rectangle edges (coordinate compression),
    so walls need not lie on a block lattice and holes may cut walls anywhere.
    Greedy merge: each free row run is grown upward as far as the same run stays
    solid, which turns a straight wall of blocks into one rectangle.
    """
    walls = _as_rects(walls)
    holes = _as_rects(holes)
    walls = walls[(walls[:, 2] > walls[:, 0]) & (walls[:, 3] > walls[:, 1])]
    if len(walls) == 0:
        return np.zeros((0, 4))
    both = np.vstack([walls, holes]).round(_COORD_DECIMALS)
    xs = np.unique(np.concatenate([both[:, 0], both[:, 2]]))
    ys = np.unique(np.concatenate([both[:, 1], both[:, 3]]))
    solid = np.zeros((len(ys) - 1, len(xs) - 1), dtype=bool)

    def cells(r):
        i0, i1 = np.searchsorted(xs, r[[0, 2]])
        j0, j1 = np.searchsorted(ys, r[[1, 3]])
        return slice(j0, j1), slice(i0, i1)

    for r in walls.round(_COORD_DECIMALS):
        solid[cells(r)] = True
    for r in holes.round(_COORD_DECIMALS):
        if r[2] > r[0] and r[3] > r[1]:
            solid[cells(r)] = False

    out = []
    todo = solid.copy()
    ny, nx = todo.shape
    for j in range(ny):
        row = todo[j]
        if not row.any():
            continue
        i = 0
        while i < nx:
            if not row[i]:
                i += 1
                continue
            i1 = i
            while i1 < nx and row[i1]:
                i1 += 1
            j1 = j + 1
            while j1 < ny and todo[j1, i:i1].all():
                j1 += 1
            todo[j:j1, i:i1] = False
            out.append((xs[i], ys[j], xs[i1], ys[j1]))
            i = i1
    return np.asarray(out, dtype=float).reshape(-1, 4)


@functools.lru_cache(maxsize=256)
def prism_sides(radius: float, tol: float = 0.01, min_sides: int = 8) -> int:
    """Fewest sides (>= min_sides) whose balanced prism is within `tol` of the circle.

    With `prism_radius`, the polygon's vertices lie outside and its edge midpoints
    inside the true circle by the same amount, radius * tan^2(pi / 2n).
    """
    n = max(3, int(min_sides))
    while radius * math.tan(math.pi / (2 * n)) ** 2 > tol:
        n += 1
    return n


def prism_radius(radius: float, sides: int) -> float:
    """Circumradius of the `sides`-gon whose radial error to the circle is balanced."""
    return 2.0 * radius / (1.0 + math.cos(math.pi / sides))


def prism_error(radius: float, sides: int) -> float:
    """Largest radial distance between the balanced prism and the true circle [m]."""
    return radius * math.tan(math.pi / (2 * sides)) ** 2


def _box_triangles(x0, y0, x1, y1, z0, z1, caps=True):
    v = np.array(
        [
            [x0, y0, z0], [x1, y0, z0], [x1, y1, z0], [x0, y1, z0],
            [x0, y0, z1], [x1, y0, z1], [x1, y1, z1], [x0, y1, z1],
        ]
    )  # fmt: skip
    f = np.array(
        [
            [0, 2, 1], [0, 3, 2],  # bottom
            [4, 5, 6], [4, 6, 7],  # top
            [0, 1, 5], [0, 5, 4],
            [1, 2, 6], [1, 6, 5],
            [2, 3, 7], [2, 7, 6],
            [3, 0, 4], [3, 4, 7],
        ]
    )  # fmt: skip
    return v, (f if caps else f[4:])


def _prism_triangles(cx, cy, r_out, sides, z0, z1, caps=True):
    v, f = _prism_template(float(r_out), int(sides), float(z0), float(z1), bool(caps))
    # Adding the centre to a template centred on 0 gives the same floats as
    # building the ring around (cx, cy) directly: cx + r cos(a) == r cos(a) + cx.
    return v + np.array([cx, cy, 0.0]), f


@functools.lru_cache(maxsize=64)
def _prism_template(r_out, sides, z0, z1, caps):
    a = 2.0 * np.pi * np.arange(sides) / sides
    ring = np.column_stack([r_out * np.cos(a), r_out * np.sin(a)])
    v = np.vstack(
        [
            np.column_stack([ring, np.full(sides, z0)]),
            np.column_stack([ring, np.full(sides, z1)]),
            [[0.0, 0.0, z0], [0.0, 0.0, z1]],
        ]
    )
    k = np.arange(sides)
    k1 = (k + 1) % sides
    cb, ct = 2 * sides, 2 * sides + 1
    side_a = np.column_stack([k, k1, sides + k1])
    side_b = np.column_stack([k, sides + k1, sides + k])
    top = np.column_stack([np.full(sides, ct), sides + k, sides + k1])
    bottom = np.column_stack([np.full(sides, cb), k1, k])
    if not caps:
        v, f = v[: 2 * sides], np.vstack([side_a, side_b])
    else:
        f = np.vstack([side_a, side_b, top, bottom])
    v.setflags(write=False)
    f.setflags(write=False)
    return v, f


def obstacle_footprint(ob: Obstacle, tol: float = 0.01) -> tuple[str, tuple]:
    """('rect', (x0, y0, x1, y1)) or ('poly', (cx, cy, circumradius, sides)) of the mesh."""
    if ob.shape == "box":
        h = 0.5 * ob.size
        return "rect", (ob.x - h, ob.y - h, ob.x + h, ob.y + h)
    r = 0.5 * ob.size
    n = prism_sides(r, tol)
    return "poly", (ob.x, ob.y, prism_radius(r, n), n)


def world_mesh(
    rects: np.ndarray,
    obstacles: Iterable[Obstacle],
    height: float,
    tol: float = 0.01,
    caps: bool = True,
) -> tuple[np.ndarray, np.ndarray]:
    """(V, 3) vertices and (3T,) int32 indices of every wall rectangle and obstacle.

    All solids span z in [0, height]; rectangles and boxes become boxes, cylinders
    balanced prisms (`prism_sides` with `tol`). `caps=False` leaves out the top
    and bottom faces, which horizontal rays and an upright robot never touch
    (half the triangles of a prism, ~10 % off a scan).
    """
    verts, faces, base = [], [], 0
    for r in _as_rects(rects):
        v, f = _box_triangles(r[0], r[1], r[2], r[3], 0.0, height, caps)
        verts.append(v)
        faces.append(f + base)
        base += len(v)
    for ob in obstacles:
        kind, g = obstacle_footprint(ob, tol)
        if kind == "rect":
            v, f = _box_triangles(*g, 0.0, height, caps)
        else:
            v, f = _prism_triangles(g[0], g[1], g[2], g[3], 0.0, height, caps)
        verts.append(v)
        faces.append(f + base)
        base += len(v)
    if not verts:
        return np.zeros((0, 3)), np.zeros(0, dtype=np.int32)
    return np.vstack(verts), np.vstack(faces).astype(np.int32).ravel()


def inside_footprints(x: float, y: float, rects: np.ndarray, obstacles: Sequence[Obstacle]) -> bool:
    """True when (x, y) lies inside a wall rectangle or an obstacle footprint."""
    r = _as_rects(rects)
    if np.any((r[:, 0] <= x) & (x <= r[:, 2]) & (r[:, 1] <= y) & (y <= r[:, 3])):
        return True
    for ob in obstacles:
        h = 0.5 * ob.size
        if ob.shape == "box":
            if abs(x - ob.x) <= h and abs(y - ob.y) <= h:
                return True
        elif (x - ob.x) ** 2 + (y - ob.y) ** 2 <= h * h:
            return True
    return False


@njit(cache=True)
def _lower_envelope(f, n, out, v, z):
    """out[q] = min over p of (q - p)^2 + f[p] (Felzenszwalb and Huttenlocher). `f` holds
    exact integers (below 2^52, `_FAR` = none): each breakpoint is a ratio of integers
    with a denominator below 2n, so its float comparisons with integers and other
    breakpoints decide as exact arithmetic would, and `out` is exact."""
    k = -1
    for q in range(n):
        if f[q] >= _FAR:
            continue
        fq = f[q] + float(q) * q
        s = -np.inf  # where parabola q starts to lie below the envelope
        while k >= 0:
            p = v[k]
            s = (fq - (f[p] + float(p) * p)) / (2.0 * (q - p))
            if s > z[k]:
                break
            k -= 1
            s = -np.inf
        k += 1
        v[k] = q
        z[k] = s
    if k < 0:
        for q in range(n):
            out[q] = _FAR
        return
    j = 0
    for q in range(n):
        while j < k and z[j + 1] <= q:
            j += 1
        p = v[j]
        out[q] = (q - p) * float(q - p) + f[p]


@njit(cache=True)
def _squared_edt(solid):
    """(ny, nx) float64 squared distance, in cells, from each cell centre to the nearest
    solid cell centre (integers, exactly those of scipy's distance_transform_edt)."""
    ny, nx = solid.shape
    m = max(ny, nx)
    f = np.empty(m)
    col = np.empty(m)
    v = np.empty(m, dtype=np.int64)
    z = np.empty(m)
    out = np.empty((ny, nx))
    for x in range(nx):
        for y in range(ny):
            f[y] = 0.0 if solid[y, x] else _FAR
        _lower_envelope(f, ny, col, v, z)
        for y in range(ny):
            out[y, x] = col[y]
    for y in range(ny):
        for x in range(nx):
            f[x] = out[y, x]
        _lower_envelope(f, nx, col, v, z)
        for x in range(nx):
            out[y, x] = col[x]
    return out


@njit(cache=True)
def _mark_discs(solid, discs, x0, y0, res, inv):
    """Mark every cell that a disc (cx, cy, r) of `discs` touches: the distance from
    the centre to the cell rectangle (0 inside) is at most r."""
    ny, nx = solid.shape
    for q in range(discs.shape[0]):
        cx, cy, rr = discs[q, 0], discs[q, 1], discs[q, 2]
        i0 = max(int(math.floor((cx - rr - x0) * inv)), 0)
        i1 = min(int(math.floor((cx + rr - x0) * inv)) + 1, nx)
        j0 = max(int(math.floor((cy - rr - y0) * inv)), 0)
        j1 = min(int(math.floor((cy + rr - y0) * inv)) + 1, ny)
        r2 = rr * rr
        for j in range(j0, j1):
            cy0 = y0 + j * res
            dy = max(max(cy0 - cy, cy - (cy0 + res)), 0.0)
            for i in range(i0, i1):
                cx0 = x0 + i * res
                dx = max(max(cx0 - cx, cx - (cx0 + res)), 0.0)
                if dy * dy + dx * dx <= r2:
                    solid[j, i] = True


class ClearanceMap:
    """Lower bound of the planar distance from a point to the static mesh.

    The mesh footprints are rasterised conservatively (a cell is solid when any
    part of a footprint touches it) and a Euclidean distance transform gives, per
    free cell, the distance between its centre and the nearest solid cell centre.
    For a point p in cell c the distance to the true footprints is at least
    edt(c) - sqrt(2) * resolution: half a diagonal from p to c's centre and half a
    diagonal from the solid centre to the farthest point of its cell.
    Outside the rasterised area the bound is 0 (always ask the exact query).
    """

    def __init__(
        self,
        rects: np.ndarray,
        obstacles: Sequence[Obstacle],
        bounds: tuple[float, float, float, float],
        resolution: float = 0.05,
        margin: float = 1.0,
        tol: float = 0.01,
    ):
        res = float(resolution)
        x0, y0 = bounds[0] - margin, bounds[1] - margin
        nx = int(math.ceil((bounds[2] + margin - x0) / res))
        ny = int(math.ceil((bounds[3] + margin - y0) / res))
        solid = np.zeros((ny, nx), dtype=bool)
        self.origin = (x0, y0)
        self.resolution = res
        self._inv = 1.0 / res

        def span(lo, hi, org, n):
            a = max(int(math.floor((lo - org) * self._inv)), 0)
            b = min(int(math.floor((hi - org) * self._inv)) + 1, n)
            return a, b

        pad = 1e-9  # a footprint edge exactly on a cell line touches both cells
        for r in _as_rects(rects):
            i0, i1 = span(r[0] - pad, r[2] + pad, x0, nx)
            j0, j1 = span(r[1] - pad, r[3] + pad, y0, ny)
            solid[j0:j1, i0:i1] = True
        discs = []
        for ob in obstacles:
            kind, g = obstacle_footprint(ob, tol)
            if kind == "rect":
                i0, i1 = span(g[0] - pad, g[2] + pad, x0, nx)
                j0, j1 = span(g[1] - pad, g[3] + pad, y0, ny)
                solid[j0:j1, i0:i1] = True
            else:
                discs.append((g[0], g[1], g[2] + pad))
        if discs:
            _mark_discs(solid, np.array(discs, dtype=float), x0, y0, res, self._inv)
        if solid.any():
            edt = np.sqrt(_squared_edt(solid)) * res
            bound = np.where(solid, 0.0, edt - math.sqrt(2.0) * res)
        else:
            bound = np.full(solid.shape, np.inf)
        self.bound = np.maximum(bound, 0.0)
        self.solid = solid
        self._nx, self._ny = nx, ny
        # Plain nested lists: a lookup plus compare costs ~30 ns against ~170 ns
        # for a numpy scalar (python -m timeit, 440 x 440 grid). Rows are converted
        # on first use: the lookups follow the robot, so most rows are never read.
        self._rows: list = [None] * ny

    def at(self, x: float, y: float) -> float:
        """Lower bound of the distance from (x, y) to the mesh footprints [m]."""
        ix = int((x - self.origin[0]) * self._inv)
        iy = int((y - self.origin[1]) * self._inv)
        if (
            0 <= ix < self._nx
            and 0 <= iy < self._ny
            and x >= self.origin[0]
            and y >= self.origin[1]
        ):
            row = self._rows[iy]
            if row is None:
                row = self._rows[iy] = self.bound[iy].tolist()
            return row[ix]
        return 0.0
