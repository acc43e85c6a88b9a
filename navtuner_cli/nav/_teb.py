"""Numba kernels of the egoTEB-style local planner: obstacle lookup, band optimisation,
timing and footprint checks, vectorised over candidates x poses (see `local_planner`).

All coordinates are in the robot frame (robot at the origin, heading 0). Bands are
stored padded in a (C, P_max, 2) array with `n[c]` valid poses each; pose 0 is the
robot and pose n[c] - 1 the fixed local goal.

The obstacle lookups (`nearest_in`) skip hash cells by the bounding boxes of their
points, and two lookups from one cell share a single walk over the rings (`_pair`);
both return exactly what the plain ring search (`nearest`) returns.
"""

from __future__ import annotations

import numpy as np
from numba import njit


@njit(cache=True)
def build_hash(pts, half, cell):
    """Counting-sort `pts` into a square grid of side 2 * half; returns the lookup tables:
    the points ordered by cell (ix * nx + iy; within a cell in their input order), the
    start of every cell's run (nx * nx + 1 entries) and nx."""
    nx = int(np.ceil(2.0 * half / cell)) + 1
    m = pts.shape[0]
    cid = np.empty(m, dtype=np.int64)
    start = np.zeros(nx * nx + 1, dtype=np.int64)
    for i in range(m):
        ix = min(max(int((pts[i, 0] + half) / cell), 0), nx - 1)
        iy = min(max(int((pts[i, 1] + half) / cell), 0), nx - 1)
        cid[i] = ix * nx + iy
        start[cid[i] + 1] += 1
    for c in range(nx * nx):
        start[c + 1] += start[c]
    fill = start[:-1].copy()
    sorted_pts = np.empty((m, 2))
    for i in range(m):
        q = fill[cid[i]]
        sorted_pts[q, 0] = pts[i, 0]
        sorted_pts[q, 1] = pts[i, 1]
        fill[cid[i]] = q + 1
    return sorted_pts, start, nx


@njit(cache=True)
def cell_bounds(sorted_pts, start, nx):
    """Bounding boxes of the hash's points, flat: per non-empty cell c (min x, max x,
    min y, max y) at 4 * c, per non-empty column ix (min x, max x) at 4 * nx * nx + 2 * ix;
    entries of empty cells and columns are undefined (never read). NaN coordinates are
    left out: such a point never becomes the nearest (every comparison with it fails)."""
    bb = np.empty(nx * nx * 4 + 2 * nx)
    col = 4 * nx * nx
    for ix in range(nx):
        if start[ix * nx + nx] == start[ix * nx]:
            continue
        cx0 = np.inf
        cx1 = -np.inf
        for c in range(ix * nx, ix * nx + nx):
            q0 = start[c]
            q1 = start[c + 1]
            if q1 == q0:
                continue
            x0 = np.inf
            x1 = -np.inf
            y0 = np.inf
            y1 = -np.inf
            for q in range(q0, q1):
                px = sorted_pts[q, 0]
                py = sorted_pts[q, 1]
                x0 = px if px < x0 else x0
                x1 = px if px > x1 else x1
                y0 = py if py < y0 else y0
                y1 = py if py > y1 else y1
            bb[4 * c] = x0
            bb[4 * c + 1] = x1
            bb[4 * c + 2] = y0
            bb[4 * c + 3] = y1
            if x0 < cx0:
                cx0 = x0
            if x1 > cx1:
                cx1 = x1
        bb[col + 2 * ix] = cx0
        bb[col + 2 * ix + 1] = cx1
    return bb


@njit(cache=True)
def _gap(v, lo, hi):
    """Signed distance from v to the interval [lo, hi] (0 inside), as v - nearest end."""
    if v < lo:
        return v - lo
    if v > hi:
        return v - hi
    return 0.0


@njit(cache=True)
def _scan(x, y, sorted_pts, q0, q1, best, qb):
    """Points q0..q1-1 in order: the first strictly nearer than `best` wins (its index)."""
    for q in range(q0, q1):
        dx = x - sorted_pts[q, 0]
        dy = y - sorted_pts[q, 1]
        d2 = dx * dx + dy * dy
        if d2 < best:
            best = d2
            qb = q
    return best, qb


@njit(cache=True, inline="always")
def nearest_in(x, y, sorted_pts, start, nx, half, cell, max_d, bb):
    """`nearest` using the boxes `bb` of `cell_bounds` (an empty `bb`: none) to skip
    cells that cannot hold the result; the same result, nearest point included.

    Rings k = 0, 1, ... of cells around the query's cell are scanned, column by column
    (ix ascending, then iy ascending), until the best squared distance is at most
    (k * cell)^2 or the rings reach max_d; the first point strictly nearer than the
    best so far wins, so among exact ties the first in this order. A ring's side columns
    are cells ix * nx + iy for consecutive iy: one contiguous run of the sorted points.

    Skipping a cell or a column whose box is no nearer than the best so far is exact:
    for a point in a box |x - px| is at least x's distance to the box, and correctly
    rounded subtraction, squaring and addition are monotone, so the point's rounded
    squared distance is at least the box's and could never pass d2 < best. The best
    value, its point and every ring's stopping test therefore come out as without
    skipping."""
    best = max_d * max_d
    qb = np.int64(-1)  # not a literal: one compiled _scan
    fx = (x + half) / cell
    fy = (y + half) / cell
    if not (abs(fx) < 2.0**62 and abs(fy) < 2.0**62):
        # NaN, infinite or so far off the grid that no ring meets it (nor can any point
        # be strictly nearer than max_d to a NaN or infinite query)
        return np.sqrt(best), np.nan, np.nan
    cx = int(fx)
    cy = int(fy)
    rings = int(max_d / cell) + 1
    col = 4 * nx * nx
    cull = bb.shape[0] > 0
    for k in range(rings + 1):
        lo = max(cy - k, 0)
        hi = min(cy + k, nx - 1)
        for ix in range(max(cx - k, 0), min(cx + k, nx - 1) + 1):
            if ix == cx - k or ix == cx + k:
                if lo > hi:
                    continue
                q0 = start[ix * nx + lo]
                q1 = start[ix * nx + hi + 1]
                if q1 > q0:
                    if not cull:
                        best, qb = _scan(x, y, sorted_pts, q0, q1, best, qb)
                        continue
                    ex = _gap(x, bb[col + 2 * ix], bb[col + 2 * ix + 1])
                    if ex * ex < best:
                        for c in range(ix * nx + lo, ix * nx + hi + 1):
                            q0 = start[c]
                            q1 = start[c + 1]
                            if q1 > q0:
                                ex = _gap(x, bb[4 * c], bb[4 * c + 1])
                                ey = _gap(y, bb[4 * c + 2], bb[4 * c + 3])
                                if ex * ex + ey * ey < best:
                                    best, qb = _scan(x, y, sorted_pts, q0, q1, best, qb)
            else:
                for iy in (cy - k, cy + k):
                    if 0 <= iy < nx:
                        c = ix * nx + iy
                        q0 = start[c]
                        q1 = start[c + 1]
                        if q1 > q0:
                            ex = 0.0
                            ey = 0.0
                            if cull:
                                ex = _gap(x, bb[4 * c], bb[4 * c + 1])
                                ey = _gap(y, bb[4 * c + 2], bb[4 * c + 3])
                            if ex * ex + ey * ey < best:
                                best, qb = _scan(x, y, sorted_pts, q0, q1, best, qb)
        # points in ring k + 1 are at least k * cell away
        if best <= (k * cell) * (k * cell):
            break
    if qb < 0:
        return np.sqrt(best), np.nan, np.nan
    return np.sqrt(best), sorted_pts[qb, 0], sorted_pts[qb, 1]


@njit(cache=True)
def _box_d2(x, y, bb, c):
    """Squared distance from (x, y) to the box of cell c (0 inside), rounded as d2."""
    ex = _gap(x, bb[4 * c], bb[4 * c + 1])
    ey = _gap(y, bb[4 * c + 2], bb[4 * c + 3])
    return ex * ex + ey * ey


@njit(cache=True, inline="always")
def _pair(xa, ya, xb, yb, sorted_pts, start, nx, cx, cy, cell, max_d, bb):
    """`nearest_in` (with the boxes `bb`, required) of two queries in the same cell
    (cx, cy) from one walk over the rings, as (squared distance, point index or -1) of
    each: each query is scanned, skipped and stopped exactly as on its own (its own best
    decides its skips and its stopping ring); the walk ends when both have stopped."""
    ba = max_d * max_d
    bq = ba
    ia = np.int64(-1)
    ib = np.int64(-1)
    on_a = True
    on_b = True
    rings = int(max_d / cell) + 1
    col = 4 * nx * nx
    for k in range(rings + 1):
        lo = max(cy - k, 0)
        hi = min(cy + k, nx - 1)
        for ix in range(max(cx - k, 0), min(cx + k, nx - 1) + 1):
            if ix == cx - k or ix == cx + k:
                if lo > hi or start[ix * nx + hi + 1] <= start[ix * nx + lo]:
                    continue
                exa = _gap(xa, bb[col + 2 * ix], bb[col + 2 * ix + 1])
                exb = _gap(xb, bb[col + 2 * ix], bb[col + 2 * ix + 1])
                use_a = on_a and exa * exa < ba
                use_b = on_b and exb * exb < bq
                if not (use_a or use_b):
                    continue
                for c in range(ix * nx + lo, ix * nx + hi + 1):
                    q0 = start[c]
                    q1 = start[c + 1]
                    if q1 > q0:
                        if use_a and _box_d2(xa, ya, bb, c) < ba:
                            ba, ia = _scan(xa, ya, sorted_pts, q0, q1, ba, ia)
                        if use_b and _box_d2(xb, yb, bb, c) < bq:
                            bq, ib = _scan(xb, yb, sorted_pts, q0, q1, bq, ib)
            else:
                for iy in (cy - k, cy + k):
                    if 0 <= iy < nx:
                        c = ix * nx + iy
                        q0 = start[c]
                        q1 = start[c + 1]
                        if q1 > q0:
                            if on_a and _box_d2(xa, ya, bb, c) < ba:
                                ba, ia = _scan(xa, ya, sorted_pts, q0, q1, ba, ia)
                            if on_b and _box_d2(xb, yb, bb, c) < bq:
                                bq, ib = _scan(xb, yb, sorted_pts, q0, q1, bq, ib)
        # points in ring k + 1 are at least k * cell away
        if ba <= (k * cell) * (k * cell):
            on_a = False
        if bq <= (k * cell) * (k * cell):
            on_b = False
        if not (on_a or on_b):
            break
    return ba, ia, bq, ib


@njit(cache=True, inline="always")
def _pose_mid(px, py, mx, my, want_p, want_m, sorted_pts, start, nx, half, cell, max_d, bb):
    """`nearest_in` distances of a pose and a midpoint (each only if wanted; 0.0 if not),
    walking the rings once when both fall in the same cell."""
    fpx = (px + half) / cell
    fpy = (py + half) / cell
    fmx = (mx + half) / cell
    fmy = (my + half) / cell
    if (
        want_p
        and want_m
        and abs(fpx) < 2.0**62
        and abs(fpy) < 2.0**62
        and abs(fmx) < 2.0**62
        and abs(fmy) < 2.0**62
    ):
        cx = int(fpx)
        cy = int(fpy)
        if int(fmx) == cx and int(fmy) == cy:
            a, _, b, _ = _pair(px, py, mx, my, sorted_pts, start, nx, cx, cy, cell, max_d, bb)
            return np.sqrt(a), np.sqrt(b)
    dp = 0.0
    dm = 0.0
    for t in range(2):  # one call site: each inlined copy costs compile time
        if want_p if t == 0 else want_m:
            x = px if t == 0 else mx
            y = py if t == 0 else my
            d, _, _ = nearest_in(x, y, sorted_pts, start, nx, half, cell, max_d, bb)
            if t == 0:
                dp = d
            else:
                dm = d
    return dp, dm


@njit(cache=True)
def nearest(x, y, sorted_pts, start, nx, half, cell, max_d):
    """Distance to the nearest point and that point; (max_d, nan, nan) if none within max_d
    (the ring search of `nearest_in`)."""
    return nearest_in(x, y, sorted_pts, start, nx, half, cell, max_d, np.empty(0))


@njit(cache=True)
def _thomas(diag, off, rhs, n, c, d, x):
    """Solve the symmetric tridiagonal system of the first `n` entries (off-diagonal
    constant `off`) into `x`, with `c` and `d` as work space."""
    c[0] = off / diag[0]
    d[0] = rhs[0] / diag[0]
    for i in range(1, n):
        den = diag[i] - off * c[i - 1]
        c[i] = off / den
        d[i] = (rhs[i] - off * d[i - 1]) / den
    x[n - 1] = d[n - 1]
    for i in range(n - 2, -1, -1):
        x[i] = d[i] - c[i] * x[i + 1]


@njit(cache=True, inline="always")
def _lookups(bands, c, m, sorted_pts, start, nx, half, cell, max_d, bb, d, qx, qy):
    """`nearest_in` of the interior poses 1..m of band c into d, qx, qy [j = pose - 1],
    two neighbouring poses at a time where they share a cell."""
    j = 0
    while j < m:
        x = bands[c, j + 1, 0]
        y = bands[c, j + 1, 1]
        if j + 1 < m:
            x2 = bands[c, j + 2, 0]
            y2 = bands[c, j + 2, 1]
            fx = (x + half) / cell
            fy = (y + half) / cell
            fx2 = (x2 + half) / cell
            fy2 = (y2 + half) / cell
            if (
                abs(fx) < 2.0**62
                and abs(fy) < 2.0**62
                and abs(fx2) < 2.0**62
                and abs(fy2) < 2.0**62
                and int(fx) == int(fx2)
                and int(fy) == int(fy2)
            ):
                a, ia, b, ib = _pair(
                    x, y, x2, y2, sorted_pts, start, nx, int(fx), int(fy), cell, max_d, bb
                )
                for t, best, q in ((j, a, ia), (j + 1, b, ib)):
                    if q < 0:
                        d[t] = np.sqrt(max_d * max_d)
                        qx[t] = np.nan
                        qy[t] = np.nan
                    else:
                        d[t] = np.sqrt(best)
                        qx[t] = sorted_pts[q, 0]
                        qy[t] = sorted_pts[q, 1]
                j += 2
                continue
        d[j], qx[j], qy[j] = nearest_in(x, y, sorted_pts, start, nx, half, cell, max_d, bb)
        j += 1


@njit(cache=True)
def optimise(
    bands, n, sorted_pts, start, nx, half, cell, radius, iters,
    w_time, w_obst, w_infl, w_nh, v_max, d_min, d_infl, max_step,
):  # fmt: skip
    """Gauss-Newton on the interior poses of every band (in place).

    Energy per band: w_time * sum |p_{i+1} - p_i|^2 / v_max^2 (the TEB time cost
    with dt_i = |dp_i| / v_max), w_obst * sum max(0, d_min - d_i)^2,
    w_infl * sum max(0, d_infl - d_i)^2 (d_i: distance from pose i to the nearest
    egocircle point) and w_nh * y_1^2 / v_max^2 (TEB's non-holonomic edge between
    the robot, whose heading is fixed, and pose 1). The obstacle Hessians are
    taken isotropic, so x and y each need one tridiagonal solve per iteration.
    """
    k_el = 2.0 * w_time / (v_max * v_max)
    k_nh = 2.0 * w_nh / (v_max * v_max)
    reach = max(d_min, d_infl)
    bb = cell_bounds(sorted_pts, start, nx)
    P = bands.shape[1]
    gx = np.empty(P)
    gy = np.empty(P)
    hx = np.empty(P)
    hy = np.empty(P)
    dx = np.empty(P)
    dy = np.empty(P)
    cw = np.empty(P)
    dw = np.empty(P)
    nd = np.empty(P)
    nqx = np.empty(P)
    nqy = np.empty(P)
    for c in range(bands.shape[0]):
        m = n[c] - 2
        if m <= 0:
            continue
        for _ in range(iters):
            _lookups(bands, c, m, sorted_pts, start, nx, half, cell, reach, bb, nd, nqx, nqy)
            for j in range(m):
                i = j + 1
                px = bands[c, i, 0]
                py = bands[c, i, 1]
                lx = 2.0 * px - bands[c, i - 1, 0] - bands[c, i + 1, 0]
                ly = 2.0 * py - bands[c, i - 1, 1] - bands[c, i + 1, 1]
                gx[j] = k_el * lx
                gy[j] = k_el * ly
                h = 1e-3 * k_el
                d = nd[j]
                qx = nqx[j]
                qy = nqy[j]
                if d < reach and d > 1e-9:
                    ux = (px - qx) / d
                    uy = (py - qy) / d
                    if d < d_min:
                        gx[j] -= 2.0 * w_obst * (d_min - d) * ux
                        gy[j] -= 2.0 * w_obst * (d_min - d) * uy
                        h += 2.0 * w_obst
                    if d < d_infl:
                        gx[j] -= 2.0 * w_infl * (d_infl - d) * ux
                        gy[j] -= 2.0 * w_infl * (d_infl - d) * uy
                        h += 2.0 * w_infl
                hx[j] = 2.0 * k_el + h
                hy[j] = 2.0 * k_el + h
            gy[0] += k_nh * bands[c, 1, 1]
            hy[0] += k_nh
            for j in range(m):
                gx[j] = -gx[j]
                gy[j] = -gy[j]
            _thomas(hx, -k_el, gx, m, cw, dw, dx)
            _thomas(hy, -k_el, gy, m, cw, dw, dy)
            for j in range(m):
                i = j + 1
                s = np.sqrt(dx[j] * dx[j] + dy[j] * dy[j])
                f = 1.0 if s <= max_step else max_step / s
                x = bands[c, i, 0] + f * dx[j]
                y = bands[c, i, 1] + f * dy[j]
                r = np.sqrt(x * x + y * y)
                if r > radius:  # local paths never leave the egocircle
                    x *= radius / r
                    y *= radius / r
                bands[c, i, 0] = x
                bands[c, i, 1] = y


@njit(cache=True)
def evaluate(
    bands, n, sorted_pts, start, nx, half, cell,
    v0, v_max, w_max, acc_v, d_min, d_infl, w_obst, w_infl,
):  # fmt: skip
    """Per band: total time, obstacle cost, inflation cost, minimum clearance (over poses
    1.. and segment midpoints), and
    per pose the time steps dt (C, P_max) and headings (C, P_max).

    Headings follow the segment directions (pose 0 keeps the robot heading 0).
    Segment speed is capped by v_max, by the turn-rate limit w_max / curvature and
    by the acceleration limit from the current speed v0; a turn also needs at
    least |turn| / w_max (TEB's time-optimal profile for a fixed path).
    """
    C = bands.shape[0]
    P = bands.shape[1]
    T = np.zeros(C)
    obst = np.zeros(C)
    infl = np.zeros(C)
    clear = np.full(C, np.inf)
    dts = np.zeros((C, P))
    th = np.zeros((C, P))
    reach = max(d_min, d_infl) + 1.0
    bb = cell_bounds(sorted_pts, start, nx)
    for c in range(C):
        v_in = max(v0, 0.0)
        prev = 0.0
        for i in range(n[c]):
            px = bands[c, i, 0]
            py = bands[c, i, 1]
            last = i == n[c] - 1
            sx = 0.0 if last else bands[c, i + 1, 0] - px
            sy = 0.0 if last else bands[c, i + 1, 1] - py
            # segment midpoints too: poses on both sides of an obstacle must not look clear
            mx = px + 0.5 * sx
            my = py + 0.5 * sy
            # pose 0 is the robot itself: no choice of band changes it
            d_pose, d_mid = _pose_mid(
                px, py, mx, my, i > 0, not last, sorted_pts, start, nx, half, cell, reach, bb
            )
            if i > 0:
                d = d_pose
                if d < d_min:
                    obst[c] += w_obst * (d_min - d) ** 2
                if d < d_infl:
                    infl[c] += w_infl * (d_infl - d) ** 2
                if d < clear[c]:
                    clear[c] = d
            if last:
                th[c, i] = prev
                break
            d = d_mid
            if d < d_min:
                obst[c] += w_obst * (d_min - d) ** 2
            if d < d_infl:
                infl[c] += w_infl * (d_infl - d) ** 2
            if d < clear[c]:
                clear[c] = d
            s = np.sqrt(sx * sx + sy * sy)
            phi = np.arctan2(sy, sx) if s > 1e-9 else prev
            turn = np.arctan2(np.sin(phi - prev), np.cos(phi - prev))
            u = v_max
            if abs(turn) > 1e-9:
                u = min(u, w_max * s / abs(turn))
            u = min(u, np.sqrt(v_in * v_in + 2.0 * acc_v * s))
            u = max(u, 1e-3)
            dt = max(s / u, abs(turn) / w_max, 1e-3)
            dts[c, i] = dt
            T[c] += dt
            th[c, i] = prev if i == 0 else phi
            v_in = u
            prev = phi
    return T, obst, infl, clear, dts, th


@njit(cache=True)
def first_collision(band, count, sorted_pts, start, nx, half, cell, robot_radius):
    """Index of the first of poses 0..count (inclusive, TEB's look-ahead) whose footprint
    touches an egocircle point, checking intermediate points where poses are further apart
    than the robot radius; -1 if none."""
    last = min(count, band.shape[0] - 1)
    for i in range(last + 1):
        d, _, _ = nearest(band[i, 0], band[i, 1], sorted_pts, start, nx, half, cell, robot_radius)
        if d < robot_radius:
            return i
        if i < last:
            sx = band[i + 1, 0] - band[i, 0]
            sy = band[i + 1, 1] - band[i, 1]
            s = np.sqrt(sx * sx + sy * sy)
            k = int(s / robot_radius)
            for q in range(1, k + 1):
                f = q / (k + 1.0)
                d, _, _ = nearest(
                    band[i, 0] + f * sx, band[i, 1] + f * sy,
                    sorted_pts, start, nx, half, cell, robot_radius,
                )  # fmt: skip
                if d < robot_radius:
                    return i + 1
    return -1
