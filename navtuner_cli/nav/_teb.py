"""Numba kernels of the egoTEB-style local planner: obstacle lookup, band optimisation,
timing and footprint checks, vectorised over candidates x poses (see `local_planner`).

All coordinates are in the robot frame (robot at the origin, heading 0). Bands are
stored padded in a (C, P_max, 2) array with `n[c]` valid poses each; pose 0 is the
robot and pose n[c] - 1 the fixed local goal.
"""

from __future__ import annotations

import numpy as np
from numba import njit


@njit(cache=True)
def build_hash(pts, half, cell):
    """Counting-sort `pts` into a square grid of side 2 * half; returns the lookup tables."""
    nx = int(np.ceil(2.0 * half / cell)) + 1
    m = pts.shape[0]
    cid = np.empty(m, dtype=np.int64)
    counts = np.zeros(nx * nx + 1, dtype=np.int64)
    for i in range(m):
        ix = min(max(int((pts[i, 0] + half) / cell), 0), nx - 1)
        iy = min(max(int((pts[i, 1] + half) / cell), 0), nx - 1)
        cid[i] = ix * nx + iy
        counts[cid[i] + 1] += 1
    start = np.cumsum(counts)
    fill = start[:-1].copy()
    order = np.empty(m, dtype=np.int64)
    for i in range(m):
        order[fill[cid[i]]] = i
        fill[cid[i]] += 1
    sorted_pts = np.empty((m, 2))
    for i in range(m):
        sorted_pts[i, 0] = pts[order[i], 0]
        sorted_pts[i, 1] = pts[order[i], 1]
    return sorted_pts, start, nx


@njit(cache=True)
def nearest(x, y, sorted_pts, start, nx, half, cell, max_d):
    """Distance to the nearest point and that point; (max_d, nan, nan) if none within max_d."""
    best = max_d * max_d
    bx = np.nan
    by = np.nan
    cx = int((x + half) / cell)
    cy = int((y + half) / cell)
    rings = int(max_d / cell) + 1
    for k in range(rings + 1):
        for ix in range(cx - k, cx + k + 1):
            if ix < 0 or ix >= nx:
                continue
            edge = ix == cx - k or ix == cx + k
            step = 1 if edge else 2 * k
            iy = cy - k
            while iy <= cy + k:
                if 0 <= iy < nx:
                    c = ix * nx + iy
                    for q in range(start[c], start[c + 1]):
                        dx = x - sorted_pts[q, 0]
                        dy = y - sorted_pts[q, 1]
                        d2 = dx * dx + dy * dy
                        if d2 < best:
                            best = d2
                            bx = sorted_pts[q, 0]
                            by = sorted_pts[q, 1]
                if step == 0:
                    break
                iy += step
        # points in ring k + 1 are at least k * cell away
        if best <= (k * cell) * (k * cell):
            break
    return np.sqrt(best), bx, by


@njit(cache=True)
def _thomas(diag, off, rhs):
    """Solve a symmetric tridiagonal system (off-diagonal constant `off`) in place."""
    n = diag.shape[0]
    c = np.empty(n)
    d = np.empty(n)
    c[0] = off / diag[0]
    d[0] = rhs[0] / diag[0]
    for i in range(1, n):
        den = diag[i] - off * c[i - 1]
        c[i] = off / den
        d[i] = (rhs[i] - off * d[i - 1]) / den
    x = np.empty(n)
    x[n - 1] = d[n - 1]
    for i in range(n - 2, -1, -1):
        x[i] = d[i] - c[i] * x[i + 1]
    return x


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
    for c in range(bands.shape[0]):
        m = n[c] - 2
        if m <= 0:
            continue
        gx = np.empty(m)
        gy = np.empty(m)
        hx = np.empty(m)
        hy = np.empty(m)
        for _ in range(iters):
            for j in range(m):
                i = j + 1
                px = bands[c, i, 0]
                py = bands[c, i, 1]
                lx = 2.0 * px - bands[c, i - 1, 0] - bands[c, i + 1, 0]
                ly = 2.0 * py - bands[c, i - 1, 1] - bands[c, i + 1, 1]
                gx[j] = k_el * lx
                gy[j] = k_el * ly
                h = 1e-3 * k_el
                d, qx, qy = nearest(px, py, sorted_pts, start, nx, half, cell, reach)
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
            dx = _thomas(hx, -k_el, gx)
            dy = _thomas(hy, -k_el, gy)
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
    for c in range(C):
        v_in = max(v0, 0.0)
        prev = 0.0
        for i in range(n[c]):
            d, _, _ = nearest(
                bands[c, i, 0], bands[c, i, 1], sorted_pts, start, nx, half, cell, reach
            )
            if i > 0:  # pose 0 is the robot itself: no choice of band changes it
                if d < d_min:
                    obst[c] += w_obst * (d_min - d) ** 2
                if d < d_infl:
                    infl[c] += w_infl * (d_infl - d) ** 2
                if d < clear[c]:
                    clear[c] = d
            if i == n[c] - 1:
                th[c, i] = prev
                break
            sx = bands[c, i + 1, 0] - bands[c, i, 0]
            sy = bands[c, i + 1, 1] - bands[c, i, 1]
            # segment midpoints too: poses on both sides of an obstacle must not look clear
            d, _, _ = nearest(
                bands[c, i, 0] + 0.5 * sx, bands[c, i, 1] + 0.5 * sy,
                sorted_pts, start, nx, half, cell, reach,
            )  # fmt: skip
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
