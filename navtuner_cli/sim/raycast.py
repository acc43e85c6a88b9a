"""Planar depth scans against the simulator's static world, compiled (no pybullet).

Every solid of the world is a vertical prism from the floor to above the sensor
plane: wall rectangles and boxes are boxes, cylinders balanced prisms, the very
solids `geometry.world_mesh` hands pybullet. A horizontal ray at the sensor's
height therefore meets the mesh exactly where, in the plane, it crosses the
edges of the solids' footprints, so a scan is a 2-D problem: each ray's nearest
crossing of a convex polygon's boundary (Cyrus-Beck clipping), from outside or,
as pybullet's ray test also reports, from inside.

`RayCaster.cast` culls the solids by distance and by the angle they subtend,
then tests only the rays that can meet each one; a 128-ray scan costs a few
microseconds where pybullet's batch ray test took about half a millisecond.
`tests/sim/test_raycast.py` compares it with pybullet's ray test, scan for scan.
"""

from __future__ import annotations

import math
from collections.abc import Iterable

import numpy as np
from numba import njit

from navtuner_cli.sim.geometry import as_rects, obstacle_footprint, prism_template
from navtuner_cli.worlds.base import Obstacle

_TWO_PI = 2.0 * math.pi


class RayCaster:
    """Scans of the fan `angles` [rad] (uniform, ascending, relative to the sensor's
    heading) against the footprints of `rects` and `obstacles` (as in `world_mesh`
    with `tol`), held as convex counter-clockwise polygons with a bounding circle
    each."""

    def __init__(
        self, rects, obstacles: Iterable[Obstacle], angles: np.ndarray, tol: float = 0.01
    ):
        self.angles = np.array(angles, dtype=float).reshape(-1)
        if len(self.angles) > 1:
            even = np.linspace(self.angles[0], self.angles[-1], len(self.angles))
            gap = self.angles[1] - self.angles[0]
            if not (gap > 0.0 and np.abs(self.angles - even).max() <= 1e-9 * gap):
                raise ValueError("the ray fan's angles must ascend evenly")
        self._cos_a = np.cos(self.angles)
        self._sin_a = np.sin(self.angles)
        def box(x0, y0, x1, y1) -> np.ndarray:
            return np.array([[x0, y0], [x1, y0], [x1, y1], [x0, y1]], dtype=float)

        polys = [box(*r) for r in as_rects(rects)]
        for ob in obstacles:
            kind, g = obstacle_footprint(ob, tol)
            if kind == "rect":
                polys.append(box(*g))
            else:
                cx, cy, r_out, sides = g
                ring = prism_template(float(r_out), int(sides), 0.0, 1.0, False)[0][:sides, :2]
                # The same floats as the mesh's vertices: template + centre.
                polys.append(ring + np.array([cx, cy]))
        counts = np.array([len(p) for p in polys], dtype=np.int64)
        self.start = np.concatenate([[0], np.cumsum(counts)]).astype(np.int64)
        self.verts = np.vstack(polys) if polys else np.zeros((0, 2))
        centres = np.array([p.mean(axis=0) for p in polys]).reshape(-1, 2)
        radii = np.array(
            [np.sqrt(((p - c) ** 2).sum(axis=1)).max() for p, c in zip(polys, centres, strict=True)]
        )
        self.circles = np.column_stack([centres, radii]).reshape(-1, 3)

    def __len__(self) -> int:
        return len(self.circles)

    def cast(self, x: float, y: float, yaw: float, length: float) -> np.ndarray:
        """(n,) distance [m] along each ray of the fan from (x, y) at heading `yaw` to
        the nearest solid boundary closer than `length`; -1 where there is none.

        Each ray's direction is the fan's unit vector rotated by `yaw`, the same
        floats as the end points given to pybullet's ray test."""
        out = np.full(len(self.angles), -1.0)
        if len(self.circles) and len(self.angles):
            _cast(
                self.verts, self.start, self.circles, float(x), float(y), float(yaw),
                self.angles, self._cos_a, self._sin_a, float(length), out,
            )  # fmt: skip
        return out


@njit(cache=True)
def _cast(verts, start, circles, x, y, yaw, angles, cos_a, sin_a, length, out):
    n = angles.shape[0]
    c, s = math.cos(yaw), math.sin(yaw)
    dx = np.empty(n)
    dy = np.empty(n)
    for k in range(n):
        dx[k] = c * cos_a[k] - s * sin_a[k]
        dy[k] = s * cos_a[k] + c * sin_a[k]
    best = np.full(n, length)
    hit = np.zeros(n, dtype=np.bool_)
    a0 = angles[0]
    step = (angles[n - 1] - a0) / (n - 1) if n > 1 else 1.0
    span = angles[n - 1] - a0
    for i in range(circles.shape[0]):
        ox = circles[i, 0] - x
        oy = circles[i, 1] - y
        r = circles[i, 2]
        d = math.sqrt(ox * ox + oy * oy)
        if d - r > length:
            continue
        if d <= r + 1e-9 or n == 1:
            _polygon(verts, start[i], start[i + 1], x, y, dx, dy, np.int64(0), n - 1, best, hit)
            continue
        half = math.asin(min(1.0, r / d))
        # Direction of the centre relative to the first ray, in [0, 2 pi).
        rel = math.atan2(oy, ox) - yaw - a0
        rel -= _TWO_PI * math.floor(rel / _TWO_PI)
        for shift in (-_TWO_PI, 0.0, _TWO_PI):
            lo = rel + shift - half
            hi = rel + shift + half
            if hi < -step or lo > span + step:
                continue
            k0 = max(0, int(math.floor(lo / step)) - 1) if n > 1 else 0
            k1 = min(n - 1, int(math.ceil(hi / step)) + 1) if n > 1 else 0
            if k0 <= k1:
                _polygon(verts, start[i], start[i + 1], x, y, dx, dy, k0, k1, best, hit)
    for k in range(n):
        if hit[k]:
            out[k] = best[k]


@njit(cache=True)
def _polygon(verts, j0, j1, x, y, dx, dy, k0, k1, best, hit):
    """Rays k0..k1 against the convex counter-clockwise polygon verts[j0:j1]: the
    nearest crossing of its boundary at 0 <= t < best[k] (entry from outside, exit
    from inside) lowers best[k] and sets hit[k]."""
    m = j1 - j0
    for k in range(k0, k1 + 1):
        ux, uy = dx[k], dy[k]
        t_lo = -np.inf
        t_hi = np.inf
        miss = False
        for e in range(m):
            ax, ay = verts[j0 + e, 0], verts[j0 + e, 1]
            nxt = j0 + (e + 1) % m
            bx, by = verts[nxt, 0], verts[nxt, 1]
            # Outward normal of a counter-clockwise edge.
            nx, ny = by - ay, ax - bx
            num = nx * (ax - x) + ny * (ay - y)  # > 0: the origin is inside this edge
            den = nx * ux + ny * uy
            if den == 0.0:
                if num < 0.0:
                    miss = True
                    break
            elif den > 0.0:  # leaving through this edge
                t = num / den
                if t < t_hi:
                    t_hi = t
            else:  # entering through this edge
                t = num / den
                if t > t_lo:
                    t_lo = t
            if t_lo > t_hi:
                miss = True
                break
        if miss:
            continue
        t = t_lo if t_lo >= 0.0 else t_hi
        if 0.0 <= t < best[k]:
            best[k] = t
            hit[k] = True
