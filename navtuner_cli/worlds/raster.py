"""Vectorised rasterisation of world geometry onto a `Grid`, and free-path checks.

A cell belongs to a rectangle when its centre lies inside it (half-open), with
at least one cell per axis so thin walls never vanish at coarse resolutions.
Rectangles are painted with a 2-D difference array (one `np.add.at` and two
cumulative sums), obstacles by testing the cell centres of a small window
around every obstacle at once: no Python loop runs per cell, rectangle or
obstacle.
"""

from __future__ import annotations

import numpy as np
from scipy import ndimage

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
    keep = (ix1 > ix0) & (iy1 > iy0)
    ix0, ix1, iy0, iy1 = ix0[keep], ix1[keep], iy0[keep], iy1[keep]
    # int16 halves the memory traffic of the sums; overlap counts stay far below 2**15.
    diff = np.zeros((ny + 1, nx + 1), dtype=np.int16)
    np.add.at(diff, (iy0, ix0), 1)
    np.add.at(diff, (iy0, ix1), -1)
    np.add.at(diff, (iy1, ix0), -1)
    np.add.at(diff, (iy1, ix1), 1)
    cover = np.cumsum(np.cumsum(diff, axis=0, dtype=np.int16), axis=1, dtype=np.int16)
    return cover[:ny, :nx] > 0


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
    padded = np.pad(~occupied, 1, constant_values=False)
    clearance = ndimage.distance_transform_edt(padded)[1:-1, 1:-1] * resolution
    # Distances are between cell centres; the margin keeps an exact tie (a disc
    # touching an occupied centre) blocked despite rounding.
    labels, _ = ndimage.label(clearance > radius + 1e-9)
    return labels


def connected(labels: np.ndarray, grid: Grid, a, b) -> bool:
    """Whether world points a and b lie in the same free component."""
    iy, ix = grid.world_to_cell([a[0], b[0]], [a[1], b[1]])
    if not np.all(grid.inside(iy, ix)):
        return False
    la, lb = labels[iy[0], ix[0]], labels[iy[1], ix[1]]
    return bool(la != 0 and la == lb)
