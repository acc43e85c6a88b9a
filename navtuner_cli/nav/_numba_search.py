"""Numba kernels of the global planner: graph search on an 8-connected cost grid.

Graph model (shared by every kernel here): nodes are flat cell indices `iy * nx + ix`
of a float cell-cost array `c` (>= 0, `inf` = not traversable). The move between
8-neighbours u and v costs `step * res * (1 + w * (c[u] + c[v]) / 2)` with step 1 or
sqrt(2), and a diagonal move is refused when either of the two orthogonal cells it
touches is not traversable (no corner cutting). Edge costs are symmetric, so a
search from the goal gives costs-to-go directly.

Priority queue: an indexed binary min-heap (`hk` keys, `hn` nodes, `pos[node]` = slot,
-1 when absent) with decrease-key, so it never holds more than one entry per cell.
The buffers are owned by the caller and reused; kernels leave `pos` all -1.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

_DY = np.array([0, 0, 1, -1, 1, 1, -1, -1], dtype=np.int64)
_DX = np.array([1, -1, 0, 0, 1, -1, 1, -1], dtype=np.int64)
_STEP = np.array(
    [1.0, 1.0, 1.0, 1.0, math.sqrt(2.0), math.sqrt(2.0), math.sqrt(2.0), math.sqrt(2.0)]
)
_SQRT2_M1 = math.sqrt(2.0) - 1.0
# A* tie-break: key = (1 - TB) * g + h prefers deeper nodes among equal f, which
# keeps the search on one of the many equal-cost grid paths; the cost excess it can
# cause is at most TB relative (far below float noise of path costs ~ 1e2 m).
TIE_BREAK = 1e-10


@njit(cache=True, inline="always")
def _edge(c, nx, ny, u, k, w, res):
    """Neighbour k of u and the move cost; (-1, 0.0) if the move is not allowed."""
    iy = u // nx
    ix = u - iy * nx
    jy = iy + _DY[k]
    jx = ix + _DX[k]
    if jy < 0 or jy >= ny or jx < 0 or jx >= nx:
        return -1, 0.0
    v = jy * nx + jx
    cv = np.float64(c[v])
    if not cv < np.inf:
        return -1, 0.0
    if k >= 4:
        if not c[iy * nx + jx] < np.inf or not c[jy * nx + ix] < np.inf:
            return -1, 0.0
    return v, _STEP[k] * res * (1.0 + w * 0.5 * (np.float64(c[u]) + cv))


@njit(cache=True, inline="always")
def _sift_up(hk, hn, pos, i):
    key = hk[i]
    node = hn[i]
    while i > 0:
        p = (i - 1) >> 1
        if hk[p] <= key:
            break
        hk[i] = hk[p]
        hn[i] = hn[p]
        pos[hn[i]] = i
        i = p
    hk[i] = key
    hn[i] = node
    pos[node] = i


@njit(cache=True, inline="always")
def _sift_down(hk, hn, pos, i, size):
    key = hk[i]
    node = hn[i]
    while True:
        left = 2 * i + 1
        if left >= size:
            break
        child = left
        right = left + 1
        if right < size and hk[right] < hk[left]:
            child = right
        if hk[child] >= key:
            break
        hk[i] = hk[child]
        hn[i] = hn[child]
        pos[hn[i]] = i
        i = child
    hk[i] = key
    hn[i] = node
    pos[node] = i


@njit(cache=True, inline="always")
def _push(hk, hn, pos, size, node, key):
    """Insert `node` or lower its key; returns the new heap size."""
    i = pos[node]
    if i >= 0:
        if key < hk[i]:
            hk[i] = key
            _sift_up(hk, hn, pos, i)
        return size
    hk[size] = key
    hn[size] = node
    pos[node] = size
    _sift_up(hk, hn, pos, size)
    return size + 1


@njit(cache=True, inline="always")
def _pop(hk, hn, pos, size):
    node = hn[0]
    pos[node] = -1
    size -= 1
    if size > 0:
        hk[0] = hk[size]
        hn[0] = hn[size]
        pos[hn[0]] = 0
        _sift_down(hk, hn, pos, 0, size)
    return node, size


@njit(cache=True)
def _propagate(c, nx, ny, w, res, field, hk, hn, pos, size):
    """Dijkstra relaxation from the cells already on the heap; returns the pops."""
    popped = 0
    while size > 0:
        u, size = _pop(hk, hn, pos, size)
        popped += 1
        fu = field[u]
        for k in range(8):
            v, e = _edge(c, nx, ny, u, k, w, res)
            if v < 0:
                continue
            nd = fu + e
            if nd < field[v]:
                field[v] = nd
                size = _push(hk, hn, pos, size, v, nd)
    return popped


@njit(cache=True)
def dijkstra_field(c, nx, ny, w, res, goal, field, hk, hn, pos):
    """Exact cost-to-goal of every cell into `field` (inf where unreachable).

    Returns the number of expanded cells."""
    field[:] = np.inf
    if not c[goal] < np.inf:
        return 0
    field[goal] = 0.0
    size = _push(hk, hn, pos, 0, goal, 0.0)
    return _propagate(c, nx, ny, w, res, field, hk, hn, pos, size)


@njit(cache=True)
def repair_field(c, nx, ny, w, res, field, y0, y1, x0, x1, hk, hn, pos):
    """Restore consistency of a cost-to-go lower bound after costs decreased.

    Every cell whose moves may have become cheaper lies in rows y0..y1-1, columns
    x0..x1-1 (the caller includes the 1-cell ring, for the corner-cutting rule).
    Afterwards field[u] <= cost(u, v) + field[v] holds for every allowed move again,
    so `field` stays an admissible, consistent A* heuristic. Returns relaxed cells."""
    size = 0
    for iy in range(max(y0, 0), min(y1, ny)):
        for ix in range(max(x0, 0), min(x1, nx)):
            u = iy * nx + ix
            if not c[u] < np.inf:
                continue
            best = field[u]
            for k in range(8):
                v, e = _edge(c, nx, ny, u, k, w, res)
                if v >= 0 and field[v] + e < best:
                    best = field[v] + e
            if best < field[u]:
                field[u] = best
                size = _push(hk, hn, pos, size, u, best)
    return _propagate(c, nx, ny, w, res, field, hk, hn, pos, size)


@njit(cache=True, inline="always")
def _octile(u, goal, nx, res):
    dy = abs(u // nx - goal // nx)
    dx = abs(u % nx - goal % nx)
    return res * (max(dx, dy) + _SQRT2_M1 * min(dx, dy))


@njit(cache=True)
def astar(
    c,
    nx,
    ny,
    w,
    res,
    goal,
    seeds,
    seed_g,
    field,
    use_field,
    g,
    parent,
    stamp,
    epoch,
    hk,
    hn,
    pos,
    closed,
):
    """A* from the seed cells (initial costs `seed_g`) to `goal`.

    Heuristic: `field` (a consistent cost-to-go lower bound) if `use_field`, else the
    octile distance (admissible because every cell cost factor is >= 1). `g`,
    `parent` and `stamp` are per-cell buffers reused across calls: a cell's entries
    are valid only when stamp >= 2 * epoch (2 * epoch + 1 once expanded), so nothing
    is cleared between searches. With `use_field` the field is sharpened afterwards
    (Adaptive A*): each expanded cell s gets h(s) = cost* - g(s), which is still a
    lower bound and consistent; after a failed search the expanded cells are proven
    unable to reach the goal and get inf.

    Returns (path cost or inf, number of expanded cells)."""
    opened = 2 * epoch
    done = opened + 1
    size = 0
    for i in range(seeds.shape[0]):
        s = seeds[i]
        h = field[s] if use_field else _octile(s, goal, nx, res)
        if not h < np.inf:
            continue
        if stamp[s] >= opened and g[s] <= seed_g[i]:
            continue
        g[s] = seed_g[i]
        parent[s] = -1
        stamp[s] = opened
        size = _push(hk, hn, pos, size, s, (1.0 - TIE_BREAK) * seed_g[i] + h)
    nclosed = 0
    found = False
    while size > 0:
        u, size = _pop(hk, hn, pos, size)
        stamp[u] = done
        closed[nclosed] = u
        nclosed += 1
        if u == goal:
            found = True
            break
        gu = g[u]
        for k in range(8):
            v, e = _edge(c, nx, ny, u, k, w, res)
            if v < 0 or stamp[v] == done:
                continue
            ng = gu + e
            if stamp[v] < opened:
                h = field[v] if use_field else _octile(v, goal, nx, res)
                if not h < np.inf:
                    stamp[v] = done  # proven dead end: never look at it again
                    continue
                stamp[v] = opened
            elif ng >= g[v]:
                continue
            else:
                h = field[v] if use_field else _octile(v, goal, nx, res)
            g[v] = ng
            parent[v] = u
            size = _push(hk, hn, pos, size, v, (1.0 - TIE_BREAK) * ng + h)
    for i in range(size):
        pos[hn[i]] = -1
    if use_field:
        if found:
            total = g[goal]
            for i in range(nclosed):
                s = closed[i]
                h = total - g[s]
                if h > field[s]:
                    field[s] = h
        else:
            for i in range(nclosed):
                field[closed[i]] = np.inf
    if found:
        return g[goal], nclosed
    return np.inf, nclosed


@njit(cache=True)
def extract_path(parent, goal, nx):
    """(N, 2) int64 cells (iy, ix) from the seed to `goal` following `parent`."""
    n = 1
    u = goal
    while parent[u] >= 0:
        u = parent[u]
        n += 1
    out = np.empty((n, 2), dtype=np.int64)
    u = goal
    for i in range(n - 1, -1, -1):
        out[i, 0] = u // nx
        out[i, 1] = u % nx
        if i > 0:
            u = parent[u]
    return out


@njit(cache=True)
def escape_seeds(c, lethal, nx, ny, w, res, start, radius_cells):
    """Ways out of a non-traversable start cell.

    Dijkstra in a window of +-radius_cells around `start` through cells that are
    merely inscribed (not lethal), priced as the highest inflation cost (cell cost
    1); the start cell itself is always allowed. Returns the traversable cells
    reached (flat indices) and their costs from the start, and the escape parents
    (window-local) for path reconstruction: (cells, costs, win_parent, win_cells)."""
    sy = start // nx
    sx = start - sy * nx
    side = 2 * radius_cells + 1
    m = side * side
    dist = np.full(m, np.inf)
    done = np.zeros(m, dtype=np.bool_)
    wparent = np.full(m, -1, dtype=np.int64)
    wcell = np.full(m, -1, dtype=np.int64)
    seeds = np.empty(m, dtype=np.int64)
    seed_g = np.empty(m, dtype=np.float64)
    nseeds = 0
    centre = radius_cells * side + radius_cells
    dist[centre] = 0.0
    wcell[centre] = start
    while True:
        best = np.inf
        bi = -1
        for i in range(m):
            if not done[i] and dist[i] < best:
                best = dist[i]
                bi = i
        if bi < 0:
            break
        done[bi] = True
        u = wcell[bi]
        if c[u] < np.inf:
            seeds[nseeds] = u
            seed_g[nseeds] = best
            nseeds += 1
            continue
        uy = u // nx
        ux = u - uy * nx
        for k in range(8):
            jy = uy + _DY[k]
            jx = ux + _DX[k]
            ly = jy - sy + radius_cells
            lx = jx - sx + radius_cells
            if jy < 0 or jy >= ny or jx < 0 or jx >= nx:
                continue
            if ly < 0 or ly >= side or lx < 0 or lx >= side:
                continue
            v = jy * nx + jx
            if lethal[v]:
                continue
            if k >= 4 and (lethal[uy * nx + jx] or lethal[jy * nx + ux]):
                continue
            cv = np.float64(c[v]) if c[v] < np.inf else 1.0
            e = _STEP[k] * res * (1.0 + w * 0.5 * (1.0 + cv))
            li = ly * side + lx
            if not done[li] and best + e < dist[li]:
                dist[li] = best + e
                wparent[li] = bi
                wcell[li] = v
    return seeds[:nseeds].copy(), seed_g[:nseeds].copy(), wparent, wcell


@njit(cache=True)
def field_at(xy, field, x0, y0, res, nx, ny):
    """field[cell] at world points (K, 2), inf off the map; cells as `Grid.world_to_cell`
    finds them (floor of the offset over the resolution)."""
    out = np.full(xy.shape[0], np.inf)
    for i in range(xy.shape[0]):
        ix = np.floor((xy[i, 0] - x0) / res)
        iy = np.floor((xy[i, 1] - y0) / res)
        if 0.0 <= ix < nx and 0.0 <= iy < ny:
            out[i] = field[np.int64(iy) * nx + np.int64(ix)]
    return out
