"""Analytic depth scans of cylinder scenes: the planners' tests and benchmarks drive
the egocircle and local planner without the pybullet simulator."""

from __future__ import annotations

import numpy as np


def cylinder_scan(pose, obstacles, angles, range_max: float = 5.5) -> np.ndarray:
    """Planar ranges [m] from `pose` (x, y, yaw) along robot-frame `angles` to the
    cylinders `obstacles` [(x, y, r), ...]; range_max + 1 where a ray hits nothing."""
    a = pose[2] + angles
    dx, dy = np.cos(a), np.sin(a)
    r = np.full(len(a), range_max + 1.0)
    for cx, cy, rad in obstacles:
        ox, oy = cx - pose[0], cy - pose[1]
        proj = ox * dx + oy * dy
        disc = rad * rad - (ox * ox + oy * oy - proj**2)
        t = proj - np.sqrt(np.maximum(disc, 0.0))
        r = np.where((disc >= 0) & (t > 0), np.minimum(r, t), r)
    r[r > range_max] = range_max + 1.0
    return r
