"""The egocircle: an egocentric polar obstacle memory around the robot (REFERENCE section 1).

`EgoCircle` owns the obstacle points the local planner sees. It keeps up to
`points_per_bin` 2-D points (robot frame) in each of `n_bins` angular cells,
bin i centred at angle -pi + (i + 0.5) * 2 pi / n_bins, nearest first.

Each `update(pose, ranges, angles, range_max)`:

1. moves the stored points by the odometry change (the difference between the
   previous and the new ground-truth pose), so obstacles that left the sensor's
   field of view are remembered;
2. clears, inside the field of view, stored points that the new scan sees
   through: a bin's observed range is the minimum over the rays falling in it
   (rays without a return count as `max_range`; bins between two rays take the
   nearer of the two), and a stored point closer than that range minus
   `clear_tolerance` is dropped;
3. inserts the new returns (range_min < r <= range_max, finite) and re-bins
   everything, keeping the nearest `points_per_bin` per bin; points beyond
   `max_range` are dropped.

Points are stored up to the sensor range (`max_range`, 5.5 m) and clipped only
at query time: `ranges(radius)` gives the per-bin minimum range clipped at the
egocircle radius d_LA, so changing d_LA at runtime needs no rebuild, and
`observation()` (the tuner's input) does not depend on the current d_LA.
`ranges` are planar distances from the robot centre along each ray at `angles`
(robot frame), as `sim.Simulator.scan` returns them.
"""

from __future__ import annotations

import numpy as np
from numba import njit


@njit(cache=True, inline="always")
def _put(b, r, x, y, k, out_xy, out_r, out_cnt):
    """Insert point (x, y) at range `r` into bin `b`, keeping the `k` nearest sorted by
    range (an equal range goes after the points already there)."""
    c = out_cnt[b]
    if c == k and r >= out_r[b, k - 1]:
        return
    j = c if c < k else k - 1
    while j > 0 and out_r[b, j - 1] > r:
        out_r[b, j] = out_r[b, j - 1]
        out_xy[b, j, 0] = out_xy[b, j - 1, 0]
        out_xy[b, j, 1] = out_xy[b, j - 1, 1]
        j -= 1
    out_r[b, j] = r
    out_xy[b, j, 0] = x
    out_xy[b, j, 1] = y
    if c < k:
        out_cnt[b] = c + 1


@njit(cache=True, inline="always")
def _bin(x, y, width, n_bins):
    """Angular bin of robot-frame point (x, y): int((atan2(y, x) + pi) / width)."""
    b = int((np.arctan2(y, x) + np.pi) / width)
    if b >= n_bins:
        return n_bins - 1
    if b < 0:
        return 0
    return b


@njit(cache=True)
def _insert(px, py, n_bins, k, max_range, out_xy, out_r, out_cnt):
    """Bin points (robot frame), keeping the `k` nearest per bin sorted by range."""
    width = 2.0 * np.pi / n_bins
    for i in range(px.shape[0]):
        x = px[i]
        y = py[i]
        r = np.sqrt(x * x + y * y)
        if r > max_range or r < 1e-6:
            continue
        _put(_bin(x, y, width, n_bins), r, x, y, k, out_xy, out_r, out_cnt)


@njit(cache=True)
def _update(xy, cnt, dx, dy, dth, scan_r, scan_a, range_min, range_max, max_range, tol, k):
    """One egocircle update; returns the new (xy, r, cnt) arrays.

    Each point's range and bin are computed once and the point goes straight into
    the new bins (`_insert`'s rules): first the moved stored points, bin by bin, then
    the scan's returns; that order decides between points at equal range."""
    n_bins = cnt.shape[0]
    width = 2.0 * np.pi / n_bins
    c = np.cos(dth)
    s = np.sin(dth)
    # Observed range per bin inside the field of view (inf: bin not observed).
    obs = np.full(n_bins, np.inf)
    n_rays = scan_r.shape[0]
    prev_b = -1
    prev_r = 0.0
    for j in range(n_rays):
        r = scan_r[j]
        if not np.isfinite(r) or r > range_max:
            r = max_range  # no return: the ray saw free space up to the sensor range
        elif r < range_min:
            prev_b = -1
            continue  # unresolved reading: says nothing about free space
        b = int((scan_a[j] + np.pi) / width)
        b = min(max(b, 0), n_bins - 1)
        if r < obs[b]:
            obs[b] = r
        if prev_b >= 0 and b - prev_b > 1:
            fill = min(prev_r, r)
            for q in range(prev_b + 1, b):
                if fill < obs[q]:
                    obs[q] = fill
        prev_b = b
        prev_r = r
    out_xy = np.zeros((n_bins, k, 2))
    out_r = np.full((n_bins, k), np.inf)
    out_cnt = np.zeros(n_bins, dtype=np.int64)
    # Move the stored points into the new robot frame and drop seen-through ones.
    for b in range(n_bins):
        for q in range(cnt[b]):
            x0 = xy[b, q, 0] - dx
            y0 = xy[b, q, 1] - dy
            x = c * x0 + s * y0
            y = -s * x0 + c * y0
            r = np.sqrt(x * x + y * y)
            nb = _bin(x, y, width, n_bins)
            if np.isfinite(obs[nb]) and r < obs[nb] - tol:
                continue
            if r > max_range or r < 1e-6:
                continue
            _put(nb, r, x, y, k, out_xy, out_r, out_cnt)
    for j in range(n_rays):
        r = scan_r[j]
        if np.isfinite(r) and range_min <= r <= range_max:
            x = r * np.cos(scan_a[j])
            y = r * np.sin(scan_a[j])
            rr = np.sqrt(x * x + y * y)
            if rr > max_range or rr < 1e-6:
                continue
            _put(_bin(x, y, width, n_bins), rr, x, y, k, out_xy, out_r, out_cnt)
    return out_xy, out_r, out_cnt


@njit(cache=True)
def _boundary_points(lethal, x0, y0, res, px, py, yaw, radius):
    """Lethal cells with a free 4-neighbour within `radius` of (px, py), as robot-frame
    points. A cell centre lies up to half a cell inside the obstacle, so each point is
    moved onto the cell's free faces (its corner where two faces are free): the
    planner's clearances are then not overestimated by half a cell."""
    ny, nx = lethal.shape
    reach = radius + res
    ix0 = max(int(np.floor((px - reach - x0) / res)), 0)
    ix1 = min(int(np.floor((px + reach - x0) / res)) + 1, nx)
    iy0 = max(int(np.floor((py - reach - y0) / res)), 0)
    iy1 = min(int(np.floor((py + reach - y0) / res)) + 1, ny)
    c, s = np.cos(yaw), np.sin(yaw)
    out = np.empty((max((iy1 - iy0) * (ix1 - ix0), 0), 2))
    m = 0
    half = 0.5 * res
    r2 = reach * reach
    for iy in range(iy0, iy1):
        for ix in range(ix0, ix1):
            if not lethal[iy, ix]:
                continue
            fs = iy > 0 and not lethal[iy - 1, ix]
            fn = iy < ny - 1 and not lethal[iy + 1, ix]
            fw = ix > 0 and not lethal[iy, ix - 1]
            fe = ix < nx - 1 and not lethal[iy, ix + 1]
            if not (fs or fn or fw or fe):
                continue
            x = x0 + (ix + 0.5) * res - px
            y = y0 + (iy + 0.5) * res - py
            if fe:
                x += half
            if fw:
                x -= half
            if fn:
                y += half
            if fs:
                y -= half
            if x * x + y * y > r2:
                continue
            out[m, 0] = c * x + s * y
            out[m, 1] = -s * x + c * y
            m += 1
    return out[:m]


@njit(cache=True)
def _static_layer(pts, n_bins, k, max_range):
    """The static layer (xy, r) of (M, 2) robot-frame points."""
    out_xy = np.zeros((n_bins, k, 2))
    out_r = np.full((n_bins, k), np.inf)
    out_cnt = np.zeros(n_bins, dtype=np.int64)
    _insert(pts[:, 0], pts[:, 1], n_bins, k, max_range, out_xy, out_r, out_cnt)
    return out_xy, out_r


@njit(cache=True)
def _static_from_lethal(lethal, x0, y0, res, px, py, yaw, radius, n_bins, k, max_range):
    """The static layer (xy, r) of `set_static(_boundary_points(...))` in one call."""
    return _static_layer(
        _boundary_points(lethal, x0, y0, res, px, py, yaw, radius), n_bins, k, max_range
    )


@njit(cache=True)
def _gather(xy, r, sxy, sr, radius):
    """Points closer than `radius`, bin by bin: a bin's stored points, then its static ones
    (the order of boolean indexing on the two arrays concatenated along the slot axis)."""
    n_bins, k = r.shape
    ks = sr.shape[1]
    out = np.empty((n_bins * (k + ks), 2))
    m = 0
    for b in range(n_bins):
        for q in range(k):
            if r[b, q] < radius:
                out[m, 0] = xy[b, q, 0]
                out[m, 1] = xy[b, q, 1]
                m += 1
        for q in range(ks):
            if sr[b, q] < radius:
                out[m, 0] = sxy[b, q, 0]
                out[m, 1] = sxy[b, q, 1]
                m += 1
    return out[:m]


class EgoCircle:
    """Polar obstacle memory in the robot frame (see the module docstring)."""

    def __init__(
        self,
        n_bins: int = 512,
        max_range: float = 5.5,
        points_per_bin: int = 3,
        range_min: float = 0.05,
        clear_tolerance: float = 0.05,
    ):
        self.n_bins = int(n_bins)
        self.max_range = float(max_range)  # [m]
        self.points_per_bin = int(points_per_bin)
        self.range_min = float(range_min)  # [m]
        self.clear_tolerance = float(clear_tolerance)  # [m]
        self.bin_width = 2.0 * np.pi / self.n_bins  # [rad]
        self.bin_angles = -np.pi + (np.arange(self.n_bins) + 0.5) * self.bin_width
        self._cos = np.cos(self.bin_angles)
        self._sin = np.sin(self.bin_angles)
        self._no_static = (np.zeros((self.n_bins, 0, 2)), np.zeros((self.n_bins, 0)))
        self.reset()

    def reset(self) -> None:
        self._xy = np.zeros((self.n_bins, self.points_per_bin, 2))
        self._r = np.full((self.n_bins, self.points_per_bin), np.inf)
        self._cnt = np.zeros(self.n_bins, dtype=np.int64)
        self._pose: np.ndarray | None = None
        self._static: tuple[np.ndarray, np.ndarray] | None = None

    @property
    def pose(self) -> np.ndarray | None:
        """World pose (x, y, theta) of the frame the points are stored in."""
        return None if self._pose is None else self._pose.copy()

    def update(
        self, pose: np.ndarray, ranges: np.ndarray, angles: np.ndarray, range_max: float
    ) -> None:
        pose = np.asarray(pose, dtype=float).reshape(3)
        if self._pose is None:
            dx = dy = dth = 0.0
        else:
            # Odometry change expressed in the previous robot frame.
            ox, oy, oth = self._pose
            wx, wy = pose[0] - ox, pose[1] - oy
            co, so = np.cos(oth), np.sin(oth)
            dx = co * wx + so * wy
            dy = -so * wx + co * wy
            dth = float(np.arctan2(np.sin(pose[2] - oth), np.cos(pose[2] - oth)))
        self._xy, self._r, self._cnt = _update(
            self._xy,
            self._cnt,
            float(dx),
            float(dy),
            float(dth),
            np.ascontiguousarray(ranges, dtype=float),
            np.ascontiguousarray(angles, dtype=float),
            self.range_min,
            float(min(range_max, self.max_range)),
            self.max_range,
            self.clear_tolerance,
            self.points_per_bin,
        )
        self._pose = pose.copy()

    def set_static(self, points: np.ndarray) -> None:
        """Points (robot frame) of the map's obstacles near the robot, merged into
        `ranges` and `points` until the next call: the known walls (and what the
        costmap remembers) stay visible to the local planner outside the sensor's
        60 deg field of view. They are not stored, moved, nor part of `observation`."""
        pts = np.ascontiguousarray(points, dtype=float).reshape(-1, 2)
        self._static = _static_layer(pts, self.n_bins, self.points_per_bin, self.max_range)

    def set_static_from_lethal(
        self, lethal: np.ndarray, x0: float, y0: float, res: float,
        px: float, py: float, yaw: float, radius: float,
    ) -> None:  # fmt: skip
        """`set_static` of the robot-frame points on the free faces of the lethal cells
        (bool (ny, nx) grid with origin (x0, y0) and cell size `res`) within `radius`
        of the robot at (px, py, yaw): each point sits on its cell's free faces (the
        corner where two are free), so clearances are not overestimated by half a
        cell. The same arrays as `set_static(_boundary_points(...))`, in one call."""
        self._static = _static_from_lethal(
            lethal, float(x0), float(y0), float(res), float(px), float(py), float(yaw),
            float(radius), self.n_bins, self.points_per_bin, self.max_range,
        )  # fmt: skip

    def min_ranges(self) -> np.ndarray:
        """(n_bins,) nearest stored range per bin, inf where a bin is empty [m]."""
        return self._r[:, 0].copy()

    def ranges(self, radius: float) -> np.ndarray:
        """(n_bins,) nearest range per bin clipped at `radius` (the egocircle radius d_LA)."""
        r = (
            self._r[:, 0]
            if self._static is None
            else np.minimum(self._r[:, 0], self._static[1][:, 0])
        )
        return np.minimum(r, float(radius))

    def points(self, radius: float) -> np.ndarray:
        """(M, 2) stored points (robot frame) closer than `radius`."""
        if self._static is None:
            sxy, sr = self._no_static
        else:
            sxy, sr = self._static
        return _gather(self._xy, self._r, sxy, sr, float(radius))

    def observation(self) -> np.ndarray:
        """(n_bins,) min(range, max_range) / max_range in [0, 1]; independent of d_LA."""
        return np.minimum(self._r[:, 0], self.max_range) / self.max_range
