"""Vectorised rasterisation of world geometry onto a `Grid`, and free-path checks.

A cell belongs to a rectangle when its centre lies inside it (half-open), with
at least one cell per axis so thin walls never vanish at coarse resolutions.
Rectangle spans are computed vectorised and painted by a compiled loop (cost:
the covered area), obstacles by testing the cell centres of a small window
around every obstacle at once: no Python loop runs per cell, rectangle or
obstacle.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from navtuner_cli.worlds.grid import Grid


def empty_grid(bounds, resolution: float) -> Grid:
    xmin, ymin, xmax, ymax = (float(v) for v in bounds)
    if resolution <= 0:
        raise ValueError(f"resolution must be positive, got {resolution}")
    nx = max(1, int(round((xmax - xmin) / resolution)))
    ny = max(1, int(round((ymax - ymin) / resolution)))
    return Grid(np.zeros((ny, nx), dtype=bool), (xmin, ymin), float(resolution))


_EPS = 1e-9


def _spans(lo, hi, origin: float, res: float, n: int, rule: str):
    u0 = (lo - origin) / res
    u1 = (hi - origin) / res
    if rule == "centre":  # centre inside; at least one cell
        a = np.ceil(u0 - 0.5 - _EPS).astype(np.int64)
        b = np.maximum(np.ceil(u1 - 0.5 - _EPS).astype(np.int64), a + 1)
    elif rule == "overlap":  # cell meets the open rectangle
        a = np.floor(u0 + _EPS).astype(np.int64)
        b = np.ceil(u1 - _EPS).astype(np.int64)
    elif rule == "inside":  # whole cell inside the rectangle
        a = np.ceil(u0 - _EPS).astype(np.int64)
        b = np.floor(u1 + _EPS).astype(np.int64)
    else:
        raise ValueError(f"unknown rasterisation rule {rule!r}")
    return np.clip(a, 0, n), np.clip(b, 0, n)


def rects_mask(rects, grid: Grid, rule: str = "centre") -> np.ndarray:
    """Bool mask of the cells covered by any of the (N, 4) rectangles.

    `rule`: "centre" (cell centre inside, at least one cell per rectangle),
    "overlap" (cell meets the rectangle) or "inside" (whole cell inside it).
    """
    ny, nx = grid.data.shape
    rects = np.asarray(rects, dtype=float).reshape(-1, 4)
    if len(rects) == 0:
        return np.zeros((ny, nx), dtype=bool)
    x0, y0 = grid.origin
    ix0, ix1 = _spans(rects[:, 0], rects[:, 2], x0, grid.resolution, nx, rule)
    iy0, iy1 = _spans(rects[:, 1], rects[:, 3], y0, grid.resolution, ny, rule)
    mask = np.zeros((ny, nx), dtype=bool)
    paint_rects(mask, iy0, iy1, ix0, ix1)
    return mask


@njit(cache=True)
def paint_rects(mask, iy0, iy1, ix0, ix1):
    """mask[iy0[k]:iy1[k], ix0[k]:ix1[k]] = True for every k (empty spans paint nothing)."""
    for k in range(iy0.shape[0]):
        for y in range(iy0[k], iy1[k]):
            for x in range(ix0[k], ix1[k]):
                mask[y, x] = True


def shapes_mask(
    x: np.ndarray, y: np.ndarray, size: np.ndarray, is_box: np.ndarray, grid: Grid
) -> np.ndarray:
    """Bool mask of cells whose centres lie inside cylinders (diameter `size`)
    or axis-aligned boxes (side `size`) centred at (x, y)."""
    ny, nx = grid.data.shape
    mask = np.zeros((ny, nx), dtype=bool)
    x = np.asarray(x, dtype=float)
    if x.size == 0:
        return mask
    y = np.asarray(y, dtype=float)
    size = np.asarray(size, dtype=float)
    is_box = np.asarray(is_box, dtype=bool)
    res = grid.resolution
    half = 0.5 * size
    # Window wide enough for the largest footprint, plus the cell it starts in.
    k = int(np.ceil(2.0 * half.max() / res)) + 2
    offs = np.arange(k)
    cx0 = np.floor((x - half - grid.origin[0]) / res).astype(np.int64)
    cy0 = np.floor((y - half - grid.origin[1]) / res).astype(np.int64)
    ix = cx0[:, None, None] + offs[None, None, :]  # (N, 1, k)
    iy = cy0[:, None, None] + offs[None, :, None]  # (N, k, 1)
    dx = grid.origin[0] + (ix + 0.5) * res - x[:, None, None]
    dy = grid.origin[1] + (iy + 0.5) * res - y[:, None, None]
    h = half[:, None, None]
    inside_box = (np.abs(dx) < h) & (np.abs(dy) < h)
    inside_cyl = dx * dx + dy * dy < h * h
    inside = np.where(is_box[:, None, None], inside_box, inside_cyl)
    # Tiny footprints still mark the cell that holds their centre.
    ciy, cix = grid.world_to_cell(x, y)
    inside |= (ix == cix[:, None, None]) & (iy == ciy[:, None, None])
    ix, iy = np.broadcast_arrays(ix, iy)
    ok = inside & (ix >= 0) & (ix < nx) & (iy >= 0) & (iy < ny)
    mask[iy[ok], ix[ok]] = True
    return mask


def obstacles_mask(obstacles, grid: Grid) -> np.ndarray:
    if not obstacles:
        return np.zeros(grid.data.shape, dtype=bool)
    x = np.fromiter((o.x for o in obstacles), float, len(obstacles))
    y = np.fromiter((o.y for o in obstacles), float, len(obstacles))
    size = np.fromiter((o.size for o in obstacles), float, len(obstacles))
    is_box = np.fromiter((o.shape == "box" for o in obstacles), bool, len(obstacles))
    return shapes_mask(x, y, size, is_box, grid)


def free_components(occupied: np.ndarray, resolution: float, radius: float) -> np.ndarray:
    """Connected-component labels (4-connected) of the cells where a disc of
    `radius` [m] fits; 0 = no room. Outside the grid counts as occupied."""
    return label4(~inflate(occupied, resolution, radius))


def inflate(occupied: np.ndarray, resolution: float, radius: float) -> np.ndarray:
    """(ny, nx) bool: cells where a disc of `radius` [m] at the centre does not fit.

    A cell is blocked when the Euclidean distance from its centre to the nearest
    occupied cell centre (outside the grid counts as occupied), sqrt(dy^2 + dx^2)
    * resolution, is not above radius + 1e-9. The margin keeps an exact tie (a
    disc touching an occupied centre) blocked despite rounding. The test is made
    per cell offset with the very floats a distance transform would give (its
    distance is sqrt of the integer dy^2 + dx^2, then times the resolution; both
    steps are monotonic), and a dilation by that set of offsets (`dilate`)
    replaces the full transform.
    """
    occupied = np.asarray(occupied, dtype=bool)
    ny, nx = occupied.shape
    thr = radius + 1e-9
    # Rows and columns beyond max(ny, nx) + 1 never matter: the border is nearer.
    n = max(ny, nx) + 1
    if thr / resolution < n:
        n = max(0, min(n, int(thr / resolution) + 2))
    d = np.arange(n + 1, dtype=np.int64)
    d2 = (d[:, None] * d[:, None] + d[None, :] * d[None, :]).astype(np.float64)
    padded = np.pad(occupied, 1, constant_values=True)
    return dilate(padded, row_reach(~(np.sqrt(d2) * resolution > thr)))[1:-1, 1:-1]


def row_reach(within: np.ndarray) -> np.ndarray:
    """(m + 1,) int64 largest |dx| with within[|dy|, |dx|] per |dy|, -1 where none.

    `within` (m + 1, k + 1) marks the cell offsets of a dilation; it must be a
    down-set in |dx| (True up to some |dx|, then False), as any disc is."""
    within = np.asarray(within, dtype=bool)
    k = within.shape[1] - 1
    last = k - np.argmax(within[:, ::-1], axis=1)
    return np.where(within.any(axis=1), last, -1).astype(np.int64)


@njit(cache=True)
def dilate(occ, reach):
    """(ny, nx) bool: out[y, x] = any occ[y + dy, x + dx] over the grid with
    |dy| < len(reach) and |dx| <= reach[|dy|] (see `row_reach`).

    Per row, the distance to the nearest occupied cell in that row, then for each
    cell a look at that distance in the 2m + 1 rows within reach: exact, for a
    cost of (2m + 1) passes over the grid instead of one per offset."""
    ny, nx = occ.shape
    far = np.int64(1) << 40  # "no occupied cell in the row"; above any reach
    h = np.empty((ny, nx), dtype=np.int64)
    for y in range(ny):
        last = -far
        for x in range(nx):
            if occ[y, x]:
                last = x
            h[y, x] = x - last
        last = 2 * far
        for x in range(nx - 1, -1, -1):
            if occ[y, x]:
                last = x
            if last - x < h[y, x]:
                h[y, x] = last - x
    out = np.zeros((ny, nx), dtype=np.bool_)
    m = reach.shape[0] - 1
    while m >= 0 and reach[m] < 0:
        m -= 1
    for y in range(ny):
        for dy in range(-m, m + 1):
            yy = y + dy
            if yy < 0 or yy >= ny:
                continue
            r = reach[abs(dy)]
            if r < 0:
                continue
            for x in range(nx):
                if h[yy, x] <= r:
                    out[y, x] = True
    return out


@njit(cache=True)
def _root(parent, a):
    while parent[a] != a:
        parent[a] = parent[parent[a]]
        a = parent[a]
    return a


@njit(cache=True)
def label4(free):
    """(ny, nx) int32 labels 1, 2, ... of the 4-connected components of `free`, 0
    elsewhere, numbered in raster order of each component's first cell (those of
    scipy.ndimage.label with its default structure).

    One raster pass with union-find on provisional labels (a new one where neither
    the cell above nor the one to the left is free; the smaller root wins), then a
    relabelling: a component's root is its first cell's label, so numbering roots
    in increasing order numbers components in raster order."""
    ny, nx = free.shape
    lab = np.zeros((ny, nx), dtype=np.int32)
    parent = np.empty(ny * nx // 2 + 2, dtype=np.int32)
    n = 0
    for y in range(ny):
        for x in range(nx):
            if not free[y, x]:
                continue
            up = lab[y - 1, x] if y > 0 else 0
            left = lab[y, x - 1] if x > 0 else 0
            if up == 0 and left == 0:
                n += 1
                parent[n] = n
                lab[y, x] = n
            elif up == 0:
                lab[y, x] = left
            elif left == 0 or left == up:
                lab[y, x] = up
            else:
                a = _root(parent, up)
                b = _root(parent, left)
                if a < b:
                    parent[b] = a
                elif b < a:
                    parent[a] = b
                lab[y, x] = min(a, b)
    final = np.zeros(n + 1, dtype=np.int32)
    m = 0
    for i in range(1, n + 1):
        r = _root(parent, i)
        if r == i:
            m += 1
            final[i] = m
        else:
            final[i] = final[r]  # r < i: numbered already
    for y in range(ny):
        for x in range(nx):
            if lab[y, x]:
                lab[y, x] = final[lab[y, x]]
    return lab


def connected(labels: np.ndarray, grid: Grid, a, b) -> bool:
    """Whether world points a and b lie in the same free component."""
    iy, ix = grid.world_to_cell([a[0], b[0]], [a[1], b[1]])
    if not np.all(grid.inside(iy, ix)):
        return False
    la, lb = labels[iy[0], ix[0]], labels[iy[1], ix[1]]
    return bool(la != 0 and la == lb)
