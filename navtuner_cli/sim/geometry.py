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
from navtuner_cli.worlds.raster import paint_rects

_COORD_DECIMALS = 6  # coordinates equal to 1 um are one grid line when merging
_FAR = 2.0**52  # "no solid cell" in the squared distance transform


def as_rects(rects) -> np.ndarray:
    """Rectangles (x0, y0, x1, y1) as an (n, 4) float array; None or empty gives (0, 4)."""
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
    walls = as_rects(walls)
    holes = as_rects(holes)
    walls = walls[(walls[:, 2] > walls[:, 0]) & (walls[:, 3] > walls[:, 1])]
    if len(walls) == 0:
        return np.zeros((0, 4))
    both = np.vstack([walls, holes]).round(_COORD_DECIMALS)
    xs = np.unique(np.concatenate([both[:, 0], both[:, 2]]))
    ys = np.unique(np.concatenate([both[:, 1], both[:, 3]]))
    walls = walls.round(_COORD_DECIMALS)
    holes = holes.round(_COORD_DECIMALS)
    holes = holes[(holes[:, 2] > holes[:, 0]) & (holes[:, 3] > holes[:, 1])]
    cells = _greedy_cover(
        len(ys) - 1,
        len(xs) - 1,
        np.searchsorted(xs, walls[:, [0, 2]]),
        np.searchsorted(ys, walls[:, [1, 3]]),
        np.searchsorted(xs, holes[:, [0, 2]]).reshape(-1, 2),
        np.searchsorted(ys, holes[:, [1, 3]]).reshape(-1, 2),
    )
    return np.column_stack(
        [xs[cells[:, 0]], ys[cells[:, 1]], xs[cells[:, 2]], ys[cells[:, 3]]]
    ).reshape(-1, 4)


@njit(cache=True)
def _greedy_cover(ny, nx, wall_i, wall_j, hole_i, hole_j):
    """(M, 4) int64 cell ranges i0, j0, i1, j1 of the greedy cover of the compressed
    grid: wall cell ranges [i0, i1) x [j0, j1) set, then hole ranges cleared; each
    solid row run, in row-major order, grows upward while the same run stays solid."""
    solid = np.zeros((ny, nx), dtype=np.bool_)
    for k in range(wall_i.shape[0]):
        solid[wall_j[k, 0] : wall_j[k, 1], wall_i[k, 0] : wall_i[k, 1]] = True
    for k in range(hole_i.shape[0]):
        solid[hole_j[k, 0] : hole_j[k, 1], hole_i[k, 0] : hole_i[k, 1]] = False
    out = np.empty((ny * nx, 4), dtype=np.int64)
    n = 0
    for j in range(ny):
        i = 0
        while i < nx:
            if not solid[j, i]:
                i += 1
                continue
            i1 = i
            while i1 < nx and solid[j, i1]:
                i1 += 1
            j1 = j + 1
            while j1 < ny and solid[j1, i:i1].all():
                j1 += 1
            solid[j:j1, i:i1] = False
            out[n, 0], out[n, 1], out[n, 2], out[n, 3] = i, j, i1, j1
            n += 1
            i = i1
    return out[:n]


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


# Box corners: bit 0 of the corner picks x1 over x0, bit 1 y1, bit 2 the top.
_BOX_X = np.array([0, 1, 1, 0, 0, 1, 1, 0], dtype=bool)
_BOX_Y = np.array([0, 0, 1, 1, 0, 0, 1, 1], dtype=bool)
_BOX_FACES = np.array(
    [
        [0, 2, 1], [0, 3, 2],  # bottom
        [4, 5, 6], [4, 6, 7],  # top
        [0, 1, 5], [0, 5, 4],
        [1, 2, 6], [1, 6, 5],
        [2, 3, 7], [2, 7, 6],
        [3, 0, 4], [3, 4, 7],
    ]
)  # fmt: skip


def _box_vertices(r: np.ndarray, z0: float, z1: float) -> np.ndarray:
    """(K, 8, 3) corners of the boxes over the (K, 4) rectangles: bottom ring, then top."""
    v = np.empty((len(r), 8, 3))
    v[:, :, 0] = np.where(_BOX_X, r[:, 2:3], r[:, 0:1])
    v[:, :, 1] = np.where(_BOX_Y, r[:, 3:4], r[:, 1:2])
    v[:, :4, 2] = z0
    v[:, 4:, 2] = z1
    return v


@functools.lru_cache(maxsize=64)
def prism_template(r_out, sides, z0, z1, caps):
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
    r_out, n = _prism_of(ob.size, tol)
    return "poly", (ob.x, ob.y, r_out, n)


@functools.lru_cache(maxsize=256)
def _prism_of(size: float, tol: float) -> tuple[float, int]:
    """(circumradius, sides) of the prism of a cylinder of diameter `size`."""
    r = 0.5 * size
    n = prism_sides(r, tol)
    return prism_radius(r, n), n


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
    Solids follow in order, walls first, then the obstacles; each solid's vertices
    and triangles form one block, and the blocks are built per kind at once.
    """
    rects = as_rects(rects)
    kinds: list = [None] * len(rects)  # per solid: None (box) or (circumradius, sides)
    boxes, centres = [], []  # obstacle boxes, prism centres, in order
    for ob in obstacles:
        kind, g = obstacle_footprint(ob, tol)
        if kind == "rect":
            boxes.append(g)
            kinds.append(None)
        else:
            centres.append((g[0], g[1], 0.0))
            kinds.append((float(g[2]), int(g[3])))
    if not kinds:
        return np.zeros((0, 3)), np.zeros(0, dtype=np.int32)
    z1 = float(height)
    box_f = _BOX_FACES if caps else _BOX_FACES[4:]
    templates = {k: prism_template(k[0], k[1], 0.0, z1, bool(caps)) for k in set(kinds) - {None}}
    n_v = np.array([8 if k is None else len(templates[k][0]) for k in kinds])
    n_f = np.array([len(box_f) if k is None else len(templates[k][1]) for k in kinds])
    v_at = np.concatenate([[0], np.cumsum(n_v)])
    f_at = np.concatenate([[0], np.cumsum(n_f)])
    verts = np.empty((v_at[-1], 3))
    faces = np.empty((f_at[-1], 3), dtype=np.int64)
    groups: dict = {}
    for i, k in enumerate(kinds):
        groups.setdefault(k, []).append(i)
    centres = np.asarray(centres, dtype=float).reshape(-1, 3)
    prism_row = np.cumsum([k is not None for k in kinds]) - 1  # solid -> row of `centres`
    for k, members in groups.items():
        idx = np.asarray(members)
        if k is None:
            v = _box_vertices(np.vstack([rects, as_rects(boxes)]), 0.0, z1)
            f = box_f
        else:
            tv, f = templates[k]
            # Adding the centre to a template centred on 0 gives the same floats as
            # building the ring around (cx, cy) directly: cx + r cos(a) == r cos(a) + cx.
            v = tv[None] + centres[prism_row[idx]][:, None, :]
        rows = v_at[idx][:, None] + np.arange(v.shape[1])
        verts[rows.ravel()] = v.reshape(-1, 3)
        frows = f_at[idx][:, None] + np.arange(len(f))
        faces[frows.ravel()] = (f[None] + v_at[idx][:, None, None]).reshape(-1, 3)
    return verts, faces.astype(np.int32).ravel()


def inside_footprints(x: float, y: float, rects: np.ndarray, obstacles: Sequence[Obstacle]) -> bool:
    """True when (x, y) lies inside a wall rectangle or an obstacle footprint."""
    r = as_rects(rects)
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


_NONE = 1 << 52  # "no solid cell" in the integer column distances


@njit(cache=True)
def _lower_envelope(f, n, out, v, zn, zd):
    """out[q] = min over p of (q - p)^2 + f[p] (Felzenszwalb and Huttenlocher), in
    int64: `f` holds squared distances (`_NONE` = no solid cell). Each breakpoint
    z = zn / zd is kept as a fraction (zd > 0; zd = 0 stands for -inf) and compared
    by cross-multiplication, so every decision is exact."""
    k = -1
    for q in range(n):
        if f[q] >= _NONE:
            continue
        fq = f[q] + q * q
        while k >= 0:
            p = v[k]
            num = fq - (f[p] + p * p)
            den = 2 * (q - p)
            if zd[k] == 0 or num * zd[k] > zn[k] * den:  # breakpoint beyond z[k]
                break
            k -= 1
        if k < 0:
            k = 0
            v[0] = q
            zn[0] = 0
            zd[0] = 0
        else:
            p = v[k]
            k += 1
            v[k] = q
            zn[k] = fq - (f[p] + p * p)
            zd[k] = 2 * (q - p)
    if k < 0:
        for q in range(n):
            out[q] = _NONE
        return
    j = 0
    for q in range(n):
        while j < k and zn[j + 1] <= q * zd[j + 1]:
            j += 1
        p = v[j]
        out[q] = (q - p) * (q - p) + f[p]


@njit(cache=True)
def _squared_edt(solid):
    """(ny, nx) float64 squared distance, in cells, from each cell centre to the nearest
    solid cell centre (integers, exactly those of scipy's distance_transform_edt);
    `_FAR` where the grid holds no solid cell.

    Per column the nearest solid cell comes from one sweep down and one up, row by
    row (contiguous in memory); the rows then take the lower envelope."""
    ny, nx = solid.shape
    col = np.empty((ny, nx), dtype=np.int64)
    last = np.full(nx, -1, dtype=np.int64)  # row of the nearest solid cell so far
    for y in range(ny):
        for x in range(nx):
            if solid[y, x]:
                last[x] = y
            d = y - last[x]
            col[y, x] = _NONE if last[x] < 0 else d * d
    last[:] = -1
    for y in range(ny - 1, -1, -1):
        for x in range(nx):
            if solid[y, x]:
                last[x] = y
            if last[x] >= 0:
                d = last[x] - y
                if d * d < col[y, x]:
                    col[y, x] = d * d
    out = np.empty((ny, nx))
    row = np.empty(nx, dtype=np.int64)
    v = np.empty(nx, dtype=np.int64)
    zn = np.empty(nx, dtype=np.int64)
    zd = np.empty(nx, dtype=np.int64)
    for y in range(ny):
        _lower_envelope(col[y], nx, row, v, zn, zd)
        for x in range(nx):
            out[y, x] = _FAR if row[x] >= _NONE else float(row[x])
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


@njit(cache=True)
def _clearance_bound(sq, solid, res, slack):
    """max(sqrt(sq) * res - slack, 0) per free cell, 0 on solid cells."""
    ny, nx = sq.shape
    out = np.empty((ny, nx))
    for y in range(ny):
        for x in range(nx):
            v = 0.0
            if not solid[y, x]:
                v = math.sqrt(sq[y, x]) * res - slack
            out[y, x] = v if v > 0.0 else 0.0
    return out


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

        boxes, discs = [], []
        for ob in obstacles:
            kind, g = obstacle_footprint(ob, tol)
            if kind == "rect":
                boxes.append(g)
            else:
                discs.append((g[0], g[1], g[2]))
        pad = 1e-9  # a footprint edge exactly on a cell line touches both cells
        r = np.vstack([as_rects(rects), as_rects(boxes)])
        if len(r):
            i0, i1 = self._spans(r[:, 0] - pad, r[:, 2] + pad, x0, nx)
            j0, j1 = self._spans(r[:, 1] - pad, r[:, 3] + pad, y0, ny)
            paint_rects(solid, j0, j1, i0, i1)
        if discs:
            d = np.array(discs, dtype=float)
            d[:, 2] += pad
            _mark_discs(solid, d, x0, y0, res, self._inv)
        if solid.any():
            bound = _clearance_bound(_squared_edt(solid), solid, res, math.sqrt(2.0) * res)
        else:
            bound = np.full(solid.shape, np.inf)
        self.bound = bound
        self.solid = solid
        self._nx, self._ny = nx, ny
        # Plain nested lists: a lookup plus compare costs ~30 ns against ~170 ns
        # for a numpy scalar (python -m timeit, 440 x 440 grid). Rows are converted
        # on first use: the lookups follow the robot, so most rows are never read.
        self._rows: list = [None] * ny

    def _spans(self, lo, hi, org: float, n: int):
        """Cell index ranges [a, b) of the intervals [lo, hi]: a = first cell (at
        least 0), b = one past the last (at most n) and, as in a Python slice, a stop
        below 0 counts from the end (only a footprint wholly below or left of the map
        has one)."""
        a = np.maximum(np.floor((lo - org) * self._inv).astype(np.int64), 0)
        b = np.minimum(np.floor((hi - org) * self._inv).astype(np.int64) + 1, n)
        b = np.where(b < 0, np.maximum(b + n, 0), b)
        return a, b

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
