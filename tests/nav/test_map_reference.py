"""The per-cycle map updates against the algorithms they replaced, bit for bit: the
costmap's fused scan update and incremental inflation, the egocircle's one-pass
update and binning, and its static layer built straight from the lethal grid. The
reference kernels below are the earlier implementations, kept verbatim."""

from __future__ import annotations

import math

import numpy as np
import pytest
from numba import njit

from navtuner_cli.nav import _numba_costmap as _k
from navtuner_cli.nav.costmap import Costmap
from navtuner_cli.nav.egocircle import EgoCircle, _boundary_points
from navtuner_cli.nav.synthetic import cylinder_scan
from navtuner_cli.worlds.grid import Grid

# (robot_radius, inflation_radius, cost_scaling, resolution)
PARAMS = [(0.177, 0.5, 10.0, 0.05), (0.3, 0.2, 3.0, 0.1), (0.1, 0.25, 10.0, 0.05)]


@njit
def _ref_scan_changes(
    lethal,
    stamp,
    scan_id,
    nx,
    ny,
    x0,
    y0,
    res,
    px,
    py,
    yaw,
    ranges,
    angles,
    range_min,
    range_max,
    clear_margin,
    clear_tol,
):
    """Cells a depth scan clears and marks (flat indices), without applying them.

    A return at r <= range_max marks its cell. Each ray clears the lethal cells it
    crosses whose centre lies within `clear_tol` [m] of the ray and projects onto it
    before r - clear_margin (before range_max for rays without a return); cells hit
    by this scan are never cleared by it. Grazing rays pass through cell corners
    only, so the centre tolerance stops them from wiping obstacle cells marked by
    a neighbouring ray. `stamp` is a per-cell scratch array: 2*scan_id = hit in this
    scan, 2*scan_id + 1 = already listed."""
    nr = ranges.shape[0]
    hit_mark = 2 * scan_id
    listed = hit_mark + 1
    hits = np.empty(nr, dtype=np.int64)
    nh = 0
    for i in range(nr):
        r = ranges[i]
        if not (r >= range_min and r <= range_max):
            continue
        th = yaw + angles[i]
        ix = int(math.floor((px + r * math.cos(th) - x0) / res))
        iy = int(math.floor((py + r * math.sin(th) - y0) / res))
        if ix < 0 or ix >= nx or iy < 0 or iy >= ny:
            continue
        u = iy * nx + ix
        hits[nh] = u
        nh += 1
        stamp[u] = hit_mark
    gx = (px - x0) / res
    gy = (py - y0) / res
    tol = clear_tol / res
    # A ray visits at most 2 cells per cell length travelled (+ its first cell).
    cleared = np.empty(nr * (2 * int(range_max / res) + 4), dtype=np.int64)
    nc = 0
    for i in range(nr):
        r = ranges[i]
        if r != r or r < range_min:
            continue  # NaN or too close: no information along the ray
        if r <= range_max:
            length = (r - clear_margin) / res
        else:
            length = range_max / res
        if length <= 0.0:
            continue
        th = yaw + angles[i]
        dx = math.cos(th)
        dy = math.sin(th)
        ix = int(math.floor(gx))
        iy = int(math.floor(gy))
        if dx > 0.0:
            sx = 1
            tmx = (ix + 1 - gx) / dx
            tdx = 1.0 / dx
        elif dx < 0.0:
            sx = -1
            tmx = (gx - ix) / -dx
            tdx = -1.0 / dx
        else:
            sx = 0
            tmx = np.inf
            tdx = np.inf
        if dy > 0.0:
            sy = 1
            tmy = (iy + 1 - gy) / dy
            tdy = 1.0 / dy
        elif dy < 0.0:
            sy = -1
            tmy = (gy - iy) / -dy
            tdy = -1.0 / dy
        else:
            sy = 0
            tmy = np.inf
            tdy = np.inf
        t = 0.0
        while t < length:
            if ix < 0 or ix >= nx or iy < 0 or iy >= ny:
                break
            u = iy * nx + ix
            if lethal[u] and stamp[u] != hit_mark and stamp[u] != listed:
                ex = ix + 0.5 - gx
                ey = iy + 0.5 - gy
                tc = ex * dx + ey * dy
                if tc >= 0.0 and tc < length and abs(ex * dy - ey * dx) <= tol:
                    cleared[nc] = u
                    nc += 1
                    stamp[u] = listed
            if tmx < tmy:
                t = tmx
                tmx += tdx
                ix += sx
            else:
                t = tmy
                tmy += tdy
                iy += sy
    marked = np.empty(nh, dtype=np.int64)
    nm = 0
    for i in range(nh):
        u = hits[i]
        if stamp[u] == hit_mark and not lethal[u]:
            marked[nm] = u
            nm += 1
        stamp[u] = listed
    return cleared[:nc].copy(), marked[:nm].copy()


@njit
def _ref_stamp(dist, cost, uy, ux, nx, ny, kdy, kdx, kd, kc, k0):
    """Lower distance and cost around lethal cell (uy, ux) with its kernel from entry k0."""
    for k in range(k0, kd.shape[0]):
        jy = uy + kdy[k]
        jx = ux + kdx[k]
        if jy < 0 or jy >= ny or jx < 0 or jx >= nx:
            continue
        v = jy * nx + jx
        if kd[k] < dist[v]:
            dist[v] = kd[k]
            cost[v] = kc[k]


@njit
def _ref_apply_changes(
    lethal, dist, cost, nx, ny, cleared, marked, kdy, kdx, kd, kc, dirty, dirty_id
):
    """Set `cleared` cells free and `marked` cells lethal; update distance and cost.

    A new lethal cell can only lower distances, so its kernel is stamped with a min.
    A cleared cell u raises the distance only of cells whose nearest lethal cell it
    was: a cell v in its kernel has dist[v] <= |v - u| (u was lethal), and where
    dist[v] < |v - u| that nearest cell is another one, which stays lethal. The rest
    are recomputed by walking the sorted kernel to the first lethal cell; as `dist`
    and `cost` are exact before the call, skipping the others changes no value.
    `dirty` is a per-cell scratch stamp. Returns the bounding box (y0, y1, x0, x1,
    exclusive ends) of the cleared cells' kernels, where costs may have decreased,
    or y0 = -1 if none."""
    for i in range(cleared.shape[0]):
        lethal[cleared[i]] = False
    for i in range(marked.shape[0]):
        lethal[marked[i]] = True
    nk = kd.shape[0]
    by0 = ny
    by1 = -1
    bx0 = nx
    bx1 = -1
    if cleared.shape[0] > 0:
        todo = np.empty(cleared.shape[0] * nk, dtype=np.int64)
        nt = 0
        for i in range(cleared.shape[0]):
            u = cleared[i]
            uy = u // nx
            ux = u - uy * nx
            for k in range(nk):
                jy = uy + kdy[k]
                jx = ux + kdx[k]
                if jy < 0 or jy >= ny or jx < 0 or jx >= nx:
                    continue
                by0 = min(by0, jy)
                by1 = max(by1, jy)
                bx0 = min(bx0, jx)
                bx1 = max(bx1, jx)
                v = jy * nx + jx
                if dirty[v] == dirty_id or dist[v] < kd[k]:
                    continue
                dirty[v] = dirty_id
                todo[nt] = v
                nt += 1
        for i in range(nt):
            v = todo[i]
            vy = v // nx
            vx = v - vy * nx
            d = np.float32(np.inf)
            cv = np.float32(0.0)
            for k in range(nk):
                jy = vy + kdy[k]
                jx = vx + kdx[k]
                if jy < 0 or jy >= ny or jx < 0 or jx >= nx:
                    continue
                if lethal[jy * nx + jx]:
                    d = kd[k]
                    cv = kc[k]
                    break
            dist[v] = d
            cost[v] = cv
    for i in range(marked.shape[0]):
        u = marked[i]
        uy = u // nx
        _ref_stamp(dist, cost, uy, u - uy * nx, nx, ny, kdy, kdx, kd, kc, 0)
    if by1 < 0:
        return -1, -1, -1, -1
    return by0, by1 + 1, bx0, bx1 + 1


@njit
def _ref_insert(px, py, n_bins, k, max_range, out_xy, out_r, out_cnt):
    """Bin points (robot frame), keeping the `k` nearest per bin sorted by range."""
    width = 2.0 * np.pi / n_bins
    for i in range(px.shape[0]):
        x = px[i]
        y = py[i]
        r = np.sqrt(x * x + y * y)
        if r > max_range or r < 1e-6:
            continue
        b = int((np.arctan2(y, x) + np.pi) / width)
        if b >= n_bins:
            b = n_bins - 1
        elif b < 0:
            b = 0
        c = out_cnt[b]
        if c == k and r >= out_r[b, k - 1]:
            continue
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


@njit
def _ref_update(xy, cnt, dx, dy, dth, scan_r, scan_a, range_min, range_max, max_range, tol, k):
    """One egocircle update; returns the new (xy, r, cnt) arrays."""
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
    # Move the stored points into the new robot frame and drop seen-through ones.
    total = 0
    for b in range(n_bins):
        total += cnt[b]
    px = np.empty(total + n_rays)
    py = np.empty(total + n_rays)
    m = 0
    for b in range(n_bins):
        for q in range(cnt[b]):
            x0 = xy[b, q, 0] - dx
            y0 = xy[b, q, 1] - dy
            x = c * x0 + s * y0
            y = -s * x0 + c * y0
            r = np.sqrt(x * x + y * y)
            nb = int((np.arctan2(y, x) + np.pi) / width)
            nb = min(max(nb, 0), n_bins - 1)
            if np.isfinite(obs[nb]) and r < obs[nb] - tol:
                continue
            px[m] = x
            py[m] = y
            m += 1
    for j in range(n_rays):
        r = scan_r[j]
        if np.isfinite(r) and range_min <= r <= range_max:
            px[m] = r * np.cos(scan_a[j])
            py[m] = r * np.sin(scan_a[j])
            m += 1
    out_xy = np.zeros((n_bins, k, 2))
    out_r = np.full((n_bins, k), np.inf)
    out_cnt = np.zeros(n_bins, dtype=np.int64)
    _ref_insert(px[:m], py[:m], n_bins, k, max_range, out_xy, out_r, out_cnt)
    return out_xy, out_r, out_cnt


def _same(a, b) -> bool:
    """Equal shape, dtype and bytes (so -0.0 differs from 0.0, NaN equals itself)."""
    a = np.ascontiguousarray(a)
    b = np.ascontiguousarray(b)
    return a.shape == b.shape and a.dtype == b.dtype and a.tobytes() == b.tobytes()


class _RefCostmap:
    """The earlier `Costmap.update` / `set_cells` on its own copies of a costmap's state."""

    def __init__(self, cm: Costmap):
        self.cm = cm
        self.lethal = cm.lethal.copy()
        self.dist = cm.dist.copy()
        self.cost = cm.cost.copy()
        self.stamp = np.zeros(self.lethal.size, dtype=np.int64)
        self.dirty = np.zeros(self.lethal.size, dtype=np.int64)
        self.scan_id = 0
        self.version = 0
        self.decreases = []
        self.last_cleared = self.last_marked = self.last_bbox = None

    def update(self, pose, ranges, angles, range_max, range_min=0.0):
        self.scan_id += 1
        cm = self.cm
        ny, nx = self.lethal.shape
        cleared, marked = _ref_scan_changes(
            self.lethal.reshape(-1), self.stamp, self.scan_id, nx, ny, cm.grid.origin[0],
            cm.grid.origin[1], cm.resolution, float(pose[0]), float(pose[1]), float(pose[2]),
            np.ascontiguousarray(ranges, dtype=np.float64),
            np.ascontiguousarray(angles, dtype=np.float64), float(range_min), float(range_max),
            cm.clear_margin, cm.clear_tolerance,
        )  # fmt: skip
        return self._apply(cleared, marked)

    def set_cells(self, cells, lethal):
        cells = np.asarray(cells, dtype=np.int64).reshape(-1, 2)
        ny, nx = self.lethal.shape
        ok = (cells[:, 0] >= 0) & (cells[:, 0] < ny) & (cells[:, 1] >= 0) & (cells[:, 1] < nx)
        flat = np.unique(cells[ok, 0] * nx + cells[ok, 1])
        change = flat[self.lethal.reshape(-1)[flat] != lethal]
        empty = np.empty(0, dtype=np.int64)
        return self._apply(empty, change) if lethal else self._apply(change, empty)

    def _apply(self, cleared, marked):
        cm = self.cm
        ny, nx = self.lethal.shape
        self.last_cleared, self.last_marked, bbox = _k.changed_cells(cleared, marked, nx)
        if cleared.size == 0 and marked.size == 0:
            self.last_bbox = None
            return False
        self.scan_id += 1
        y0, y1, x0, x1 = _ref_apply_changes(
            self.lethal.reshape(-1), self.dist.reshape(-1), self.cost.reshape(-1), nx, ny,
            cleared, marked, cm._kdy, cm._kdx, cm._kd, cm._kc, self.dirty, self.scan_id,
        )  # fmt: skip
        self.version += 1
        if y0 >= 0:
            self.decreases.append((self.version, (int(y0), int(y1), int(x0), int(x1))))
        self.last_bbox = bbox
        return True


def _assert_costmaps_equal(cm: Costmap, ref: _RefCostmap):
    for name in ("lethal", "dist", "cost", "last_cleared", "last_marked"):
        assert _same(getattr(cm, name), getattr(ref, name)), name
    assert cm.grid.data is cm.lethal
    assert cm.version == ref.version
    assert cm.decreases == ref.decreases
    assert cm.last_bbox == ref.last_bbox


def _world(rng, ny, nx):
    """Random blobs, a wall along part of the rim and single cells."""
    g = np.zeros((ny, nx), dtype=bool)
    for _ in range(12):
        y, x = rng.integers(0, ny), rng.integers(0, nx)
        g[y : y + rng.integers(1, 6), x : x + rng.integers(1, 6)] = True
    g[0, : nx // 2] = g[:, -1] = True
    g[rng.random((ny, nx)) < 0.02] = True
    return g


@pytest.mark.parametrize("params", PARAMS)
def test_costmap_updates_equal_the_reference(params):
    rr, ir, cs, res = params
    rng = np.random.default_rng(11)
    ny, nx = 50, 64
    cm = Costmap(
        Grid(data=_world(rng, ny, nx), origin=(-1.0, 0.5), resolution=res),
        robot_radius=rr, inflation_radius=ir, cost_scaling=cs,
    )  # fmt: skip
    ref = _RefCostmap(cm)
    w, h = nx * res, ny * res
    n_clear = n_mark = 0
    for step in range(150):
        if step % 25 == 24:
            cells = np.argwhere(cm.lethal)[rng.choice(int(cm.lethal.sum()), 10, replace=False)]
            assert cm.set_cells(cells, False) == ref.set_cells(cells, False)
        elif step % 25 == 12:
            cells = np.stack([rng.integers(-2, ny + 2, 10), rng.integers(-2, nx + 2, 10)], axis=1)
            assert cm.set_cells(cells, True) == ref.set_cells(cells, True)
        else:
            # Poses on and off the map (near the rim the kernels are clipped).
            pose = (
                -1.0 + rng.uniform(-0.1, 1.1) * w,
                0.5 + rng.uniform(-0.1, 1.1) * h,
                rng.uniform(-np.pi, np.pi),
            )
            n_rays = int(rng.choice([1, 7, 128]))
            if step % 3:
                angles = np.linspace(-np.pi / 6, np.pi / 6, n_rays)
            else:
                angles = np.sort(rng.uniform(-np.pi, np.pi, n_rays))
            range_max = float(rng.choice([2.0, 3.0]))
            ranges = rng.uniform(0.0, 2.5, n_rays)
            ranges[rng.random(n_rays) < 0.25] = range_max + 1.0  # no return
            ranges[rng.random(n_rays) < 0.05] = np.nan
            ranges[rng.random(n_rays) < 0.05] = range_max  # a return right at range_max
            range_min = float(rng.choice([0.0, 0.1]))
            a = cm.update(pose, ranges, angles, range_max, range_min=range_min)
            b = ref.update(pose, ranges, angles, range_max, range_min=range_min)
            assert a == b
        n_clear += len(ref.last_cleared)
        n_mark += len(ref.last_marked)
        _assert_costmaps_equal(cm, ref)
    assert n_clear > 100 and n_mark > 100  # both kinds of change really happened


def test_costmap_without_changes_equals_the_reference():
    cm = Costmap(Grid(data=np.zeros((20, 20), dtype=bool), origin=(0.0, 0.0), resolution=0.1), 0.2)
    ref = _RefCostmap(cm)
    no_return = np.full(5, 9.0), np.linspace(-0.3, 0.3, 5)
    for _ in range(2):
        assert cm.update((1.0, 1.0, 0.0), *no_return, 3.0) is ref.update(
            (1.0, 1.0, 0.0), *no_return, 3.0
        )
        _assert_costmaps_equal(cm, ref)
    assert cm.set_cells(np.empty((0, 2)), True) is ref.set_cells(np.empty((0, 2)), True) is False
    _assert_costmaps_equal(cm, ref)


class _RefEgoCircle:
    """The earlier `EgoCircle.update` and `set_static`, on the same parameters."""

    def __init__(self, ego: EgoCircle):
        self.ego = ego
        self._xy = np.zeros((ego.n_bins, ego.points_per_bin, 2))
        self._r = np.full((ego.n_bins, ego.points_per_bin), np.inf)
        self._cnt = np.zeros(ego.n_bins, dtype=np.int64)
        self._pose = None
        self._static = None

    def update(self, pose, ranges, angles, range_max):
        e = self.ego
        pose = np.asarray(pose, dtype=float).reshape(3)
        if self._pose is None:
            dx = dy = dth = 0.0
        else:
            ox, oy, oth = self._pose
            wx, wy = pose[0] - ox, pose[1] - oy
            co, so = np.cos(oth), np.sin(oth)
            dx = co * wx + so * wy
            dy = -so * wx + co * wy
            dth = float(np.arctan2(np.sin(pose[2] - oth), np.cos(pose[2] - oth)))
        self._xy, self._r, self._cnt = _ref_update(
            self._xy, self._cnt, float(dx), float(dy), float(dth),
            np.ascontiguousarray(ranges, dtype=float), np.ascontiguousarray(angles, dtype=float),
            e.range_min, float(min(range_max, e.max_range)), e.max_range, e.clear_tolerance,
            e.points_per_bin,
        )  # fmt: skip
        self._pose = pose.copy()

    def set_static(self, points):
        e = self.ego
        pts = np.ascontiguousarray(points, dtype=float).reshape(-1, 2)
        xy = np.zeros((e.n_bins, e.points_per_bin, 2))
        r = np.full((e.n_bins, e.points_per_bin), np.inf)
        cnt = np.zeros(e.n_bins, dtype=np.int64)
        _ref_insert(pts[:, 0], pts[:, 1], e.n_bins, e.points_per_bin, e.max_range, xy, r, cnt)
        self._static = (xy, r)


def _assert_egocircles_equal(ego: EgoCircle, ref: _RefEgoCircle):
    for name in ("_xy", "_r", "_cnt"):
        assert _same(getattr(ego, name), getattr(ref, name)), name
    assert (ego._static is None) == (ref._static is None)
    if ref._static is not None:
        assert _same(ego._static[0], ref._static[0]) and _same(ego._static[1], ref._static[1])


@pytest.mark.parametrize(("n_bins", "k"), [(512, 3), (64, 1), (37, 4)])
def test_egocircle_updates_equal_the_reference(n_bins, k):
    rng = np.random.default_rng(n_bins + k)
    ego = EgoCircle(n_bins, max_range=5.5, points_per_bin=k)
    ref = _RefEgoCircle(ego)
    scene = [(rng.uniform(-4, 4), rng.uniform(-4, 4), rng.uniform(0.1, 0.6)) for _ in range(25)]
    pose = np.zeros(3)
    stored = 0
    for step in range(120):
        if step % 30 == 29:
            pose = pose + (rng.uniform(-2, 2), rng.uniform(-2, 2), rng.uniform(-3, 3))  # a jump
        else:
            pose = pose + (rng.normal(0, 0.05), rng.normal(0, 0.05), rng.normal(0, 0.1))
        if step % 4 == 3:
            angles = np.sort(rng.uniform(-np.pi, np.pi, 200))  # all around, with gaps
        else:
            angles = np.linspace(-np.pi / 6, np.pi / 6, 128)
        ranges = cylinder_scan(pose, scene, angles)
        ranges[rng.random(len(ranges)) < 0.05] = np.nan
        ranges[rng.random(len(ranges)) < 0.05] = 0.01  # below range_min
        if step % 5 == 0:
            # Repeated rays: equal ranges in one bin (ties keep the earlier point first).
            angles = np.repeat(angles[::4], 4)
            ranges = np.repeat(ranges[::4], 4)
        range_max = 5.5 if step % 7 else 3.0
        ego.update(pose, ranges, angles, range_max)
        ref.update(pose, ranges, angles, range_max)
        stored += int(ref._cnt.sum())
        _assert_egocircles_equal(ego, ref)
    assert stored > 20 * n_bins * k // 10  # the memory was really in use


def test_egocircle_edge_points_equal_the_reference():
    """Points on the -x axis (bins 0 / n-1), at the origin, beyond max_range and on bin
    edges, through `set_static` and through stored points moved by a zero odometry."""
    ego = EgoCircle(16, max_range=2.0, points_per_bin=2)
    ref = _RefEgoCircle(ego)
    edges = -np.pi + np.arange(17) * (2 * np.pi / 16)
    pts = [(-1.0, 0.0), (-1.0, -0.0), (0.0, 0.0), (1e-7, 0.0), (3.0, 0.0), (2.0, 0.0)]
    pts += [(np.cos(a), np.sin(a)) for a in edges] + [(0.5, 0.5), (0.5, 0.5), (-0.5, 0.5)]
    pts = np.array(pts)
    ego.set_static(pts)
    ref.set_static(pts)
    _assert_egocircles_equal(ego, ref)
    angles = np.concatenate([edges, [np.pi, -np.pi, 0.0]])
    ranges = np.concatenate([np.linspace(0.5, 1.9, 17), [1.0, 1.0, 2.5]])
    for _ in range(3):
        ego.update((0.0, 0.0, 0.0), ranges, angles, 2.0)
        ref.update((0.0, 0.0, 0.0), ranges, angles, 2.0)
        _assert_egocircles_equal(ego, ref)
    # Returns at the smallest kept range (1e-6 m), stored and then moved.
    ego = EgoCircle(16, max_range=2.0, points_per_bin=2, range_min=0.0)
    ref = _RefEgoCircle(ego)
    ranges = np.array([5e-7, 1e-6, 2e-6, 5e-6, 1.0])
    angles = np.array([0.1, 0.2, 0.3, 0.4, 0.5])
    for pose in ((0.0, 0.0, 0.0), (0.0, 0.0, 0.0), (1e-7, 0.0, 0.0)):
        ego.update(pose, ranges, angles, 2.0)
        ref.update(pose, ranges, angles, 2.0)
        _assert_egocircles_equal(ego, ref)


def _grids(rng):
    yield np.zeros((30, 30), dtype=bool)
    yield np.ones((30, 30), dtype=bool)
    for density in (0.05, 0.3, 0.7):
        yield rng.random((45, 38)) < density
    g = np.zeros((40, 40), dtype=bool)
    g[0, :] = g[-1, :] = g[:, 0] = g[:, -1] = True
    g[10:20, 5:9] = True
    yield g


def test_static_from_lethal_equals_set_static_of_the_reference_points():
    rng = np.random.default_rng(4)
    ego = EgoCircle(512, max_range=5.5)
    ref = _RefEgoCircle(ego)
    n_pts = 0
    for lethal in _grids(rng):
        ny, nx = lethal.shape
        for _ in range(15):
            res = float(rng.choice([0.05, 0.1]))
            x0, y0 = rng.uniform(-2, 2, 2)
            # Robot anywhere from outside the map to its corners: clipped windows.
            px = x0 + rng.uniform(-0.3, 1.3) * nx * res
            py = y0 + rng.uniform(-0.3, 1.3) * ny * res
            yaw, radius = rng.uniform(-np.pi, np.pi), float(rng.choice([0.5, 1.5, 3.0, 6.0]))
            args = (lethal, x0, y0, res, px, py, yaw, radius)
            pts = _boundary_points(*args)
            ego.set_static_from_lethal(*args)
            ref.set_static(pts)
            _assert_egocircles_equal(ego, ref)
            ego.set_static(pts)
            _assert_egocircles_equal(ego, ref)
            n_pts += len(pts)
    assert n_pts > 1000
