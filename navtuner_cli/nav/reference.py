"""The reference path of an episode and distances to it (SPL and the RL reward).

The reference is the shortest 8-connected path (no corner cutting) on the true
map inflated by the robot radius: a cell is blocked when its centre is within
robot_radius of an occupied cell's centre, the costmap's inscribed rule. Cost is
uniform, so the path cost is its length; the paper's D* Lite on the same grid
finds the same cost. The path is the chain of cell centres from the start cell to
the goal cell and l_min is exactly that polyline's length.

Unreachable goal: `reference_path` returns (empty (0, 2) array, nan) rather than
raising, so world generation can use it to reject start/goal pairs.
"""

from __future__ import annotations

import numpy as np

from navtuner_cli.nav.global_planner import grid_shortest_path
from navtuner_cli.worlds import raster
from navtuner_cli.worlds.grid import Grid


def inflated_blocked(grid: Grid, robot_radius: float) -> np.ndarray:
    """(ny, nx) bool: cells whose centre is within robot_radius of an occupied centre.

    A dilation by the disc of cell offsets (dy, dx) with sqrt(dy^2 + dx^2) * res <=
    robot_radius: the same test, in the same floats, as the Euclidean distance
    transform's sqrt(dy^2 + dx^2) of the nearest occupied cell times res (both sides
    are monotonic in dy^2 + dx^2), for a compiled dilation instead of a full transform.
    """
    occ = np.asarray(grid.data, dtype=bool)
    if not occ.any():
        return occ.copy()
    res = float(grid.resolution)
    r = float(robot_radius)
    if not r >= 0.0:  # negative or NaN: no distance is within reach
        return np.zeros_like(occ)
    ny, nx = occ.shape
    n = min(int(np.floor(r / res)) + 1, max(ny, nx))
    d = np.arange(n + 1, dtype=np.int64)
    d2 = (d[:, None] * d[:, None] + d[None, :] * d[None, :]).astype(np.float64)
    return raster.dilate(occ, raster.row_reach(np.sqrt(d2) * res <= r))


def reference_path(true_grid: Grid, start_xy, goal_xy, robot_radius: float):
    """(path xy (N, 2) [m], l_min [m]) of the shortest path; (empty, nan) if none."""
    blocked = inflated_blocked(true_grid, robot_radius)
    cost = np.where(blocked, np.float32(np.inf), np.float32(0.0))
    sy, sx = true_grid.world_to_cell(float(start_xy[0]), float(start_xy[1]))
    gy, gx = true_grid.world_to_cell(float(goal_xy[0]), float(goal_xy[1]))
    found = grid_shortest_path(
        cost,
        (int(sy), int(sx)),
        (int(gy), int(gx)),
        resolution=true_grid.resolution,
        cost_weight=0.0,
    )
    if found is None:
        return np.empty((0, 2)), float("nan")
    cells, length = found
    xs, ys = true_grid.cell_to_world(cells[:, 0], cells[:, 1])
    return np.stack([xs, ys], axis=1), float(length)


def distance_to_path(points_xy, path_xy) -> np.ndarray:
    """Distance [m] from each point (M, 2) to the polyline `path_xy` (N, 2).

    A one-point path is a point; an empty path gives inf."""
    p = np.asarray(points_xy, dtype=np.float64).reshape(-1, 2)
    q = np.asarray(path_xy, dtype=np.float64).reshape(-1, 2)
    if q.shape[0] == 0:
        return np.full(p.shape[0], np.inf)
    if q.shape[0] == 1:
        return np.hypot(p[:, 0] - q[0, 0], p[:, 1] - q[0, 1])
    a = q[:-1]
    ab = q[1:] - a
    len2 = np.einsum("ij,ij->i", ab, ab)
    out = np.empty(p.shape[0])
    # Chunks keep the (points x segments) temporaries small for long paths.
    chunk = max(1, 2_000_000 // a.shape[0])
    for i in range(0, p.shape[0], chunk):
        ap = p[i : i + chunk, None, :] - a[None]
        with np.errstate(invalid="ignore", divide="ignore"):
            t = np.einsum("mij,ij->mi", ap, ab) / len2
        t = np.clip(np.nan_to_num(t, nan=0.0), 0.0, 1.0)
        d = ap - t[..., None] * ab[None]
        out[i : i + chunk] = np.sqrt(np.einsum("mij,mij->mi", d, d).min(axis=1))
    return out
