"""Numba kernels of the costmap: depth-scan ray traversal and incremental inflation.

Arrays are flat views of (ny, nx) grids. The inflation kernel is the list of cell
offsets within the kernel radius sorted by distance (`kdy`, `kdx`, `kd` [m], and
`kc`, the cell cost at that distance), so the nearest lethal cell of any cell is the
first lethal hit when walking the kernel.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit


@njit(cache=True)
def scan_changes(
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
    hits,
    cleared,
    ray_cos,
    ray_sin,
):
    """Cells a depth scan clears and marks (flat indices), without applying them.

    A return at r <= range_max marks its cell. Each ray clears the lethal cells it
    crosses whose centre lies within `clear_tol` [m] of the ray and projects onto it
    before r - clear_margin (before range_max for rays without a return); cells hit
    by this scan are never cleared by it. Grazing rays pass through cell corners
    only, so the centre tolerance stops them from wiping obstacle cells marked by
    a neighbouring ray. `stamp` is a per-cell scratch array: 2*scan_id = hit in this
    scan, 2*scan_id + 1 = already listed. `hits` (n_rays), `cleared` (at least
    `clear_capacity`), `ray_cos` and `ray_sin` (n_rays) are scratch buffers; returns
    the numbers of cleared and marked cells, listed at the start of `cleared` and
    of `hits`."""
    nr = ranges.shape[0]
    hit_mark = 2 * scan_id
    listed = hit_mark + 1
    for i in range(nr):
        th = yaw + angles[i]
        ray_cos[i] = math.cos(th)
        ray_sin[i] = math.sin(th)
    nh = 0
    for i in range(nr):
        r = ranges[i]
        if not (r >= range_min and r <= range_max):
            continue
        ix = int(math.floor((px + r * ray_cos[i] - x0) / res))
        iy = int(math.floor((py + r * ray_sin[i] - y0) / res))
        if ix < 0 or ix >= nx or iy < 0 or iy >= ny:
            continue
        u = iy * nx + ix
        hits[nh] = u
        nh += 1
        stamp[u] = hit_mark
    gx = (px - x0) / res
    gy = (py - y0) / res
    tol = clear_tol / res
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
        dx = ray_cos[i]
        dy = ray_sin[i]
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
    nm = 0
    for i in range(nh):
        u = hits[i]
        if stamp[u] == hit_mark and not lethal[u]:
            hits[nm] = u
            nm += 1
        stamp[u] = listed
    return nc, nm


def clear_capacity(n_rays, range_max, res):
    """Size of `scan_changes`'s `cleared` buffer: a ray visits at most 2 cells per
    cell length travelled (+ its first cell)."""
    return n_rays * (2 * int(range_max / res) + 4)


@njit(cache=True, inline="always")
def _stamp(dist, cost, uy, ux, nx, ny, kdy, kdx, kd, kc, k0):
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


@njit(cache=True, inline="always")
def _stamp_flat(dist, cost, u, kflat, kd, kc):
    """`_stamp` from entry 0 around a lethal cell whose whole kernel lies on the map."""
    for k in range(kd.shape[0]):
        v = u + kflat[k]
        if kd[k] < dist[v]:
            dist[v] = kd[k]
            cost[v] = kc[k]


@njit(cache=True)
def apply_changes(
    lethal, dist, cost, nx, ny, cleared, marked, kdy, kdx, kd, kc, kflat, kfirst, kr, dirty,
    dirty_id,
):  # fmt: skip
    """Set `cleared` cells free and `marked` cells lethal; update distance and cost.

    A new lethal cell can only lower distances, so its kernel is stamped with a min.
    A cleared cell u raises the distance only of cells whose nearest lethal cell it
    was: a cell v in its kernel has dist[v] <= |v - u| (u was lethal), and where
    dist[v] < |v - u| that nearest cell is another one, which stays lethal. The rest
    are recomputed by walking the sorted kernel to the first lethal cell; as `dist`
    and `cost` are exact before the call, skipping the others changes no value.
    The walk starts at the first entry as far as u (`kfirst`): nearer entries were
    free, and those among them marked now are covered by the marked cells' stamps;
    the cost is a function of the distance, so which of two equally near lethal
    cells is found first does not matter.

    `kflat` holds the kernel offsets as flat index steps and `kr` its half-width in
    cells, so cells whose kernel lies on the map skip the bounds checks. `dirty` is
    a per-cell scratch stamp. Returns the bounding box (y0, y1, x0, x1, exclusive
    ends) of the cleared cells' kernels, where costs may have decreased, or y0 = -1
    if none."""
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
        start = np.empty(cleared.shape[0] * nk, dtype=np.int64)
        nt = 0
        for i in range(cleared.shape[0]):
            u = cleared[i]
            uy = u // nx
            ux = u - uy * nx
            # The kernel reaches kr cells along both axes, so this is the box of
            # its cells on the map.
            by0 = min(by0, max(uy - kr, 0))
            by1 = max(by1, min(uy + kr, ny - 1))
            bx0 = min(bx0, max(ux - kr, 0))
            bx1 = max(bx1, min(ux + kr, nx - 1))
            for k in range(nk):
                jy = uy + kdy[k]
                jx = ux + kdx[k]
                if jy < 0 or jy >= ny or jx < 0 or jx >= nx:
                    continue
                v = jy * nx + jx
                if dirty[v] == dirty_id or dist[v] < kd[k]:
                    continue
                dirty[v] = dirty_id
                todo[nt] = v
                start[nt] = kfirst[k] if dist[v] == kd[k] else 0
                nt += 1
        for i in range(nt):
            v = todo[i]
            vy = v // nx
            vx = v - vy * nx
            d = np.float32(np.inf)
            cv = np.float32(0.0)
            if vy >= kr and vy < ny - kr and vx >= kr and vx < nx - kr:
                for k in range(start[i], nk):
                    if lethal[v + kflat[k]]:
                        d = kd[k]
                        cv = kc[k]
                        break
            else:
                for k in range(start[i], nk):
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
        ux = u - uy * nx
        if uy >= kr and uy < ny - kr and ux >= kr and ux < nx - kr:
            _stamp_flat(dist, cost, u, kflat, kd, kc)
        else:
            _stamp(dist, cost, uy, ux, nx, ny, kdy, kdx, kd, kc, 0)
    if by1 < 0:
        return -1, -1, -1, -1
    return by0, by1 + 1, bx0, bx1 + 1


@njit(cache=True)
def inflate_all(lethal, dist, cost, nx, ny, kdy, kdx, kd, kc):
    """Distance and cost of every cell from the lethal mask alone (`dist` inf and
    `cost` 0 on entry). Only lethal cells with a free 4-neighbour stamp their
    kernel: the nearest lethal cell of a free cell is one of them (a lethal cell
    with all four neighbours lethal has a neighbour closer to any free cell), so
    the result equals the exact Euclidean transform cut at the kernel radius."""
    for uy in range(ny):
        for ux in range(nx):
            u = uy * nx + ux
            if not lethal[u]:
                continue
            dist[u] = kd[0]
            cost[u] = kc[0]
            if (
                (uy == 0 or lethal[u - nx])
                and (uy == ny - 1 or lethal[u + nx])
                and (ux == 0 or lethal[u - 1])
                and (ux == nx - 1 or lethal[u + 1])
            ):
                continue
            _stamp(dist, cost, uy, ux, nx, ny, kdy, kdx, kd, kc, 1)


@njit(cache=True)
def changed_cells(cleared, marked, nx):
    """(K, 2) (iy, ix) of the flat `cleared` and `marked` cells and the bounding box
    (iy0, iy1, ix0, ix1, exclusive ends) of both (zeros when there are none)."""
    lc = np.empty((cleared.shape[0], 2), dtype=np.int64)
    lm = np.empty((marked.shape[0], 2), dtype=np.int64)
    y0 = x0 = np.iinfo(np.int64).max
    y1 = x1 = np.iinfo(np.int64).min
    for src, dst in ((cleared, lc), (marked, lm)):
        for i in range(src.shape[0]):
            iy = src[i] // nx
            ix = src[i] - iy * nx
            dst[i, 0] = iy
            dst[i, 1] = ix
            y0 = min(y0, iy)
            y1 = max(y1, iy)
            x0 = min(x0, ix)
            x1 = max(x1, ix)
    if y1 < y0:
        return lc, lm, (0, 0, 0, 0)
    return lc, lm, (y0, y1 + 1, x0, x1 + 1)


@njit(cache=True)
def update_from_scan(
    lethal, dist, cost, stamp, dirty, scan_id, nx, ny, x0, y0, res, px, py, yaw, ranges,
    angles, range_min, range_max, clear_margin, clear_tol, kdy, kdx, kd, kc, kflat, kfirst,
    kr, hits, cleared, ray_cos, ray_sin,
):  # fmt: skip
    """`scan_changes`, `changed_cells` and, if any cell changed, `apply_changes` (with
    dirty stamp scan_id + 1) in one call. Returns the (K, 2) cleared and marked
    cells, their bounding box, the decrease box of `apply_changes` (y0 = -1 if
    none) and whether any cell changed."""
    nc, nm = scan_changes(
        lethal, stamp, scan_id, nx, ny, x0, y0, res, px, py, yaw, ranges, angles, range_min,
        range_max, clear_margin, clear_tol, hits, cleared, ray_cos, ray_sin,
    )  # fmt: skip
    cl = cleared[:nc]
    mk = hits[:nm]
    lc, lm, bbox = changed_cells(cl, mk, nx)
    if nc == 0 and nm == 0:
        return lc, lm, bbox, (-1, -1, -1, -1), False
    dec = apply_changes(
        lethal, dist, cost, nx, ny, cl, mk, kdy, kdx, kd, kc, kflat, kfirst, kr, dirty,
        scan_id + 1,
    )  # fmt: skip
    return lc, lm, bbox, dec, True
