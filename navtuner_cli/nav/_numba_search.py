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
`dijkstra_field`, which reaches the whole map, uses a bucket queue instead.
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
def _neighbour(nx, ny, u, iy, ix, k):
    """Neighbour k of u = iy * nx + ix, -1 off the map."""
    jy = iy + _DY[k]
    jx = ix + _DX[k]
    if jy < 0 or jy >= ny or jx < 0 or jx >= nx:
        return -1
    return jy * nx + jx


@njit(cache=True, inline="always")
def _move_cost(c, u, v, k, w, res):
    """(allowed, cost) of the move k from u to its neighbour v (the module's model).

    Apart from `_neighbour` so that a search can skip a neighbour (closed, or with
    a field value no move from u can lower) before pricing the move."""
    cv = np.float64(c[v])
    if not cv < np.inf:
        return False, 0.0
    if k >= 4:
        if not c[u + _DX[k]] < np.inf or not c[v - _DX[k]] < np.inf:
            return False, 0.0
    return True, _STEP[k] * res * (1.0 + w * 0.5 * (np.float64(c[u]) + cv))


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
        iy = u // nx
        ix = u - iy * nx
        for k in range(8):
            v = _neighbour(nx, ny, u, iy, ix, k)
            if v < 0 or not field[v] > fu:
                continue
            ok, e = _move_cost(c, u, v, k, w, res)
            if not ok:
                continue
            nd = fu + e
            if nd < field[v]:
                field[v] = nd
                size = _push(hk, hn, pos, size, v, nd)
    return popped


@njit(cache=True, inline="always")
def _bucket_unlink(head, nxt, prv, slot, u):
    a = prv[u]
    b = nxt[u]
    if a >= 0:
        nxt[a] = b
    else:
        head[slot[u]] = b
    if b >= 0:
        prv[b] = a
    slot[u] = -1


@njit(cache=True)
def dijkstra_field(c, nx, ny, w, res, goal, field, nxt, slot):
    """Exact cost-to-goal of every cell into `field` (inf where unreachable).

    A bucket queue (Dial's algorithm) instead of the heap: bucket b holds the cells
    whose tentative value d has int(d * (1 / res)) == b, as doubly linked lists in
    a ring of slots longer than the longest move, scanned in turn until all are
    empty. Every move costs at least `res`, so a cell mostly settles the
    first time it is scanned; when rounding leaves a relaxed neighbour in the
    bucket being scanned it is simply scanned again (label correcting). The result
    does not depend on the scan order: on termination every reached cell has been
    scanned with its final value, so field[v] == min over moves u->v of
    field[u] + cost (the same float sums as the heap's), field[goal] == 0, and for
    positive move costs that fixpoint is unique. `nxt` and `slot` are per-cell
    int64 scratch (the heap's `hn` and `pos` buffers): the list links and each
    cell's slot, -1 when in none, so `slot` must be all -1 on entry, as `pos` is,
    and is so again on return. Returns the number of scanned cells."""
    field[:] = np.inf
    if not c[goal] < np.inf:
        return 0
    n = nx * ny
    cmax = 0.0
    for i in range(n):
        ci = np.float64(c[i])
        if ci < np.inf and ci > cmax:
            cmax = ci
    inv = 1.0 / res
    # Buckets a move can reach ahead of the scanned one, plus slack for rounding.
    span = math.sqrt(2.0) * (1.0 + w * cmax) + 3.0
    nb = 8
    while nb < span:
        nb *= 2
    mask = nb - 1
    head = np.full(nb, -1, dtype=np.int64)
    prv = np.empty(n, dtype=np.int64)
    field[goal] = 0.0
    head[0] = goal
    nxt[goal] = -1
    prv[goal] = -1
    slot[goal] = 0
    queued = 1
    scanned = 0
    b = 0
    while queued > 0:
        s = b & mask
        while head[s] >= 0:
            u = head[s]
            _bucket_unlink(head, nxt, prv, slot, u)
            queued -= 1
            scanned += 1
            fu = field[u]
            iy = u // nx
            ix = u - iy * nx
            for k in range(8):
                v = _neighbour(nx, ny, u, iy, ix, k)
                if v < 0 or not field[v] > fu:
                    continue
                ok, e = _move_cost(c, u, v, k, w, res)
                if not ok:
                    continue
                nd = fu + e
                if nd < field[v]:
                    field[v] = nd
                    t = np.int64(nd * inv) & mask
                    if slot[v] >= 0:
                        if slot[v] == t:
                            continue
                        _bucket_unlink(head, nxt, prv, slot, v)
                    else:
                        queued += 1
                    h = head[t]
                    nxt[v] = h
                    prv[v] = -1
                    if h >= 0:
                        prv[h] = v
                    head[t] = v
                    slot[v] = t
        b += 1
    return scanned


@njit(cache=True)
def repair_field(c, nx, ny, w, res, field, boxes, hk, hn, pos):
    """Restore consistency of a cost-to-go lower bound after costs decreased.

    Every cell whose moves may have become cheaper lies in one of the boxes, rows
    (y0, y1, x0, x1) of `boxes`: rows y0..y1-1, columns x0..x1-1 (the caller
    includes the 1-cell ring, for the corner-cutting rule). Afterwards
    field[u] <= cost(u, v) + field[v] holds for every allowed move again, so `field`
    stays an admissible, consistent A* heuristic.

    The union of the boxes is scanned once, row by row, and then relaxed in one
    Dijkstra pass. That equals repairing the boxes one after the other, float for
    float: either way the result is the unique D with D[v] = min(field[v],
    D[u] + cost(u, v) over the moves into v from any u if v is in a box, else from
    the u with D[u] < field[u]); every candidate the one-by-one order sees from a
    cell's intermediate value is matched or beaten by that cell's final one
    (tests/nav/test_planner_kernels.py holds the one-by-one reference). Returns the
    relaxed cells."""
    nb = boxes.shape[0]
    lo = np.empty(nb, dtype=np.int64)  # the row's column intervals, sorted by start
    hi = np.empty(nb, dtype=np.int64)
    ylo = ny
    yhi = 0
    for i in range(nb):
        ylo = min(ylo, max(boxes[i, 0], 0))
        yhi = max(yhi, min(boxes[i, 1], ny))
    size = np.int64(0)  # typed int64 from the start: one compiled _propagate
    for iy in range(ylo, yhi):
        m = 0
        for i in range(nb):
            if boxes[i, 0] <= iy < boxes[i, 1]:
                a = max(boxes[i, 2], 0)
                b = min(boxes[i, 3], nx)
                if a >= b:
                    continue
                j = m
                while j > 0 and lo[j - 1] > a:
                    lo[j] = lo[j - 1]
                    hi[j] = hi[j - 1]
                    j -= 1
                lo[j] = a
                hi[j] = b
                m += 1
        end = 0
        for i in range(m):
            for ix in range(max(lo[i], end), hi[i]):
                u = iy * nx + ix
                if not c[u] < np.inf:
                    continue
                best = field[u]
                for k in range(8):
                    v = _neighbour(nx, ny, u, iy, ix, k)
                    if v < 0 or not field[v] < best:
                        continue
                    ok, e = _move_cost(c, u, v, k, w, res)
                    if ok and field[v] + e < best:
                        best = field[v] + e
                if best < field[u]:
                    field[u] = best
                    size = _push(hk, hn, pos, size, u, best)
            end = max(end, hi[i])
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
        iy = u // nx
        ix = u - iy * nx
        for k in range(8):
            v = _neighbour(nx, ny, u, iy, ix, k)
            if v < 0 or stamp[v] == done:
                continue
            ok, e = _move_cost(c, u, v, k, w, res)
            if not ok:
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
def _block_sum(a, lo, n):
    """a[lo:lo + n].sum() for n <= 128: numpy's unrolled leaf of its pairwise sum."""
    if n < 8:
        out = 0.0
        for i in range(lo, lo + n):
            out += a[i]
        return out
    r = a[lo : lo + 8].copy()
    i = 8
    m = n - n % 8
    while i < m:
        for j in range(8):
            r[j] += a[lo + i + j]
        i += 8
    out = ((r[0] + r[1]) + (r[2] + r[3])) + ((r[4] + r[5]) + (r[6] + r[7]))
    while i < n:
        out += a[lo + i]
        i += 1
    return out


@njit(cache=True)
def _pairwise_sum(a):
    """a.sum() as numpy computes it, bit for bit: blocks of up to 128 summed by
    `_block_sum`, longer runs split at n // 2 rounded down to a multiple of 8 and
    the halves added. numpy recurses; this walks the same tree with an explicit
    stack (cached numba code must not be recursive)."""
    n = a.shape[0]
    if n <= 128:
        return _block_sum(a, np.int64(0), n)  # not a literal 0: one compiled _block_sum
    flo = np.empty(64, dtype=np.int64)  # frames: start, length, left half done, its sum
    fn = np.empty(64, dtype=np.int64)
    fdone = np.zeros(64, dtype=np.bool_)
    fleft = np.empty(64)
    top = 0
    flo[0] = 0
    fn[0] = n
    while True:
        m = fn[top]
        if m > 128:
            half = m // 2
            half -= half % 8
            flo[top + 1] = flo[top]
            fn[top + 1] = half
            fdone[top + 1] = False
            top += 1
            continue
        val = _block_sum(a, flo[top], m)
        top -= 1
        while top >= 0 and fdone[top]:
            val = fleft[top] + val
            top -= 1
        if top < 0:
            return val
        fleft[top] = val
        fdone[top] = True
        half = fn[top] // 2
        half -= half % 8
        flo[top + 1] = flo[top] + half
        fn[top + 1] = fn[top] - half
        fdone[top + 1] = False
        top += 1


# `plan_to_goal` outcomes (its first return value).
PLAN_OFF_MAP = 0  # start or goal cell off the map: nothing done
PLAN_GOAL_BLOCKED = 1  # goal cell not traversable: field not touched
PLAN_NO_ESCAPE = 2  # field synced; the start has no way out
PLAN_UNREACHABLE = 3  # field synced and searched; no path
PLAN_FOUND = 4


@njit(cache=True)
def plan_to_goal(
    c,
    lethal,
    nx,
    ny,
    w,
    res,
    x0,
    y0,
    gres,
    x,
    y,
    goal_x,
    goal_y,
    goal,
    field,
    field_version,
    version,
    boxes,
    escape_cells,
    g,
    parent,
    stamp,
    epoch,
    hk,
    hn,
    pos,
    closed,
):
    """One replan of `GlobalPlanner`: field sync, seeds, A*, path in world coordinates.

    The start cell is (x, y)'s as `Grid.world_to_cell` finds it (origin x0, y0, cell
    side gres); `goal` is the flat goal cell or -1 off the map. The field is built
    from scratch on the first plan (`field_version` < 0) or when it lost the goal,
    else the decrease `boxes` (ring included) are repaired if the costmap `version`
    moved. A non-traversable start is left by `escape_seeds` within `escape_cells`.
    A* runs as `astar(..., use_field=True)` with `epoch` + 1.

    Returns (outcome PLAN_*, path cost, expanded cells, field built, path (N, 2) world
    xy: start point, cell centres, goal point, cells (N, 2) (iy, ix), path length as
    numpy's sum of the segment lengths)."""
    no_path = np.empty((0, 2), dtype=np.float64)
    no_cells = np.empty((0, 2), dtype=np.int64)
    fx = np.floor((x - x0) / gres)
    fy = np.floor((y - y0) / gres)
    if goal < 0 or not (0.0 <= fx < nx and 0.0 <= fy < ny):
        return PLAN_OFF_MAP, np.inf, 0, False, no_path, no_cells, 0.0
    if not c[goal] < np.inf:
        return PLAN_GOAL_BLOCKED, np.inf, 0, False, no_path, no_cells, 0.0
    built = False
    if field_version < 0 or field[goal] != 0.0:
        dijkstra_field(c, nx, ny, w, res, goal, field, hn, pos)
        built = True
    elif version != field_version and boxes.shape[0] > 0:
        repair_field(c, nx, ny, w, res, field, boxes, hk, hn, pos)
    start = np.int64(fy) * nx + np.int64(fx)
    escape = not c[start] < np.inf
    if escape:
        seeds, seed_g, wparent, wcell = escape_seeds(c, lethal, nx, ny, w, res, start, escape_cells)
        if seeds.shape[0] == 0:
            return PLAN_NO_ESCAPE, np.inf, 0, built, no_path, no_cells, 0.0
    else:
        seeds = np.full(1, start, dtype=np.int64)
        seed_g = np.zeros(1)
        wparent = no_cells[:, 0]
        wcell = no_cells[:, 0]
    total, expanded = astar(
        c, nx, ny, w, res, goal, seeds, seed_g, field, np.bool_(True),
        g, parent, stamp, epoch + 1, hk, hn, pos, closed,
    )  # fmt: skip
    if not total < np.inf:
        return PLAN_UNREACHABLE, np.inf, expanded, built, no_path, no_cells, 0.0
    tail = extract_path(parent, goal, nx)
    npre = 0
    wi = -1
    if escape:
        first = tail[0, 0] * nx + tail[0, 1]
        for i in range(wcell.shape[0]):
            if wcell[i] == first:
                wi = wparent[i]
                break
        j = wi
        while j >= 0:
            npre += 1
            j = wparent[j]
    n = npre + tail.shape[0]
    cells = np.empty((n, 2), dtype=np.int64)
    j = wi
    for i in range(npre - 1, -1, -1):
        u = wcell[j]
        cells[i, 0] = u // nx
        cells[i, 1] = u % nx
        j = wparent[j]
    cells[npre:] = tail
    path = np.empty((n, 2), dtype=np.float64)
    for i in range(n):
        path[i, 0] = x0 + (np.float64(cells[i, 1]) + 0.5) * gres
        path[i, 1] = y0 + (np.float64(cells[i, 0]) + 0.5) * gres
    path[0, 0] = x
    path[0, 1] = y
    path[n - 1, 0] = goal_x
    path[n - 1, 1] = goal_y
    length = 0.0
    if n > 1:
        seg = np.empty(n - 1)
        for i in range(n - 1):
            seg[i] = np.hypot(path[i + 1, 0] - path[i, 0], path[i + 1, 1] - path[i, 1])
        length = _pairwise_sum(seg)
    return PLAN_FOUND, total, expanded, built, path, cells, length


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
