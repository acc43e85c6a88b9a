"""One local-planning cycle of the egoTEB-style planner as a single compiled call.

`cycle` runs steps 1-6 of `local_planner` (gaps, seeds, class tracking, TEB
optimisation and timing, cost-to-go, selection, feasibility check, command) from
the egocircle's arrays, the global path and the navigation field, and returns
arrays; `LocalPlanner.plan` only packs its inputs and wraps the outputs. Keeping
the whole cycle in one call removes the Python work between the kernels, which
cost more than the kernels themselves.

Arithmetic follows the C library (atan2, sin, cos) and numpy's hypot, so the
floats do not depend on numpy's vectorised implementations. All coordinates are
robot-frame unless named `_w` (world frame).
"""

from __future__ import annotations

import numpy as np
from numba import njit

from navtuner_cli.nav import _numba_search, _teb
from navtuner_cli.nav.egocircle import _gather
from navtuner_cli.nav.gaps import _find

# Indices into the float configuration vector `cfg` (built by `LocalPlanner`).
RADIUS = 0  # d_LA: egocircle radius [m]
GOAL_TOL = 1  # [m]
ROBOT_RADIUS = 2  # gap inflation [m]
HASH_CELL = 3  # [m]
SPACING = 4  # band pose spacing [m]
W_TIME = 5
W_OBST = 6
W_INFL = 7
W_NH = 8
MAX_V = 9  # [m/s]
D_MIN = 10  # obstacle distance below which the hard-ish cost acts (centre distance) [m]
D_INF = 11  # inflation distance (centre distance) [m]
MAX_STEP = 12  # optimiser step cap [m]
MAX_W = 13  # [rad/s]
ACC_V = 14  # [m/s^2]
ACC_W = 15  # [rad/s^2]
OBST_SCALE = 16  # selection weight of obstacle + inflation costs
UNREACHABLE = 17  # cost-to-go penalty of a band end without a field value [m]
HYSTERESIS = 18
PREFER_INITIAL = 19
BLOCKING = 20  # switching blocking period [s]
FOOTPRINT = 21  # robot radius + footprint padding [m]
TURN_LOOKAHEAD = 22  # [m]
TURN_SPEED_FLOOR = 23
PERIOD = 24  # local planning period [s]
N_CFG = 25

# Outcome codes of `cycle`.
GOAL_REACHED = 0
FEASIBLE = 1
INFEASIBLE = 2


@njit(cache=True)
def atan2_many(y, x):
    """Element-wise arctan2 with the C library's atan2."""
    out = np.empty(y.shape[0])
    for i in range(y.shape[0]):
        out[i] = np.arctan2(y[i], x[i])
    return out


@njit(cache=True)
def path_ahead(path, px, py, c, s, radius):
    """Index of the path point nearest (px, py); the robot-frame polyline from the robot
    (the origin) along the path from there, up to and including its first point at
    least `radius` from the robot (the rest cannot reach the cut at the egocircle);
    and that point's index in the polyline (-1 if the path ends inside).
    `c`, `s`: cosine and sine of the robot heading."""
    m = path.shape[0]
    i_r = 0
    best = np.inf
    for i in range(m):
        d = np.hypot(path[i, 0] - px, path[i, 1] - py)
        if d < best:
            best = d
            i_r = i
    out = np.empty((m - i_r + 1, 2))
    out[0, 0] = 0.0
    out[0, 1] = 0.0
    k = 1
    cut = -1
    for i in range(i_r, m):
        dx = path[i, 0] - px
        dy = path[i, 1] - py
        x = c * dx + s * dy
        y = -s * dx + c * dy
        out[k, 0] = x
        out[k, 1] = y
        k += 1
        if np.hypot(x, y) >= radius:
            cut = k - 1
            break
    return i_r, out[:k], cut


@njit(cache=True)
def points_to_robot(xy, x0, y0, c, s):
    """Robot-frame coordinates of (K, 2) world points (robot at x0, y0; heading cos c, sin s)."""
    out = np.empty((xy.shape[0], 2))
    for i in range(xy.shape[0]):
        dx = xy[i, 0] - x0
        dy = xy[i, 1] - y0
        out[i, 0] = c * dx + s * dy
        out[i, 1] = -s * dx + c * dy
    return out


@njit(cache=True)
def points_to_world(xy, x0, y0, c, s):
    """World coordinates of (K, 2) robot-frame points."""
    out = np.empty((xy.shape[0], 2))
    for i in range(xy.shape[0]):
        out[i, 0] = x0 + c * xy[i, 0] - s * xy[i, 1]
        out[i, 1] = y0 + s * xy[i, 0] + c * xy[i, 1]
    return out


@njit(cache=True)
def class_pairs(ang, bounds, n_bins, width, margin):
    """(class, gap) index pairs: the previous goal at angle ang[class] falls in the gap's
    arc (bounds[gap] = right, left bin) widened by `margin` bins on each side."""
    m = ang.shape[0] * bounds.shape[0]
    ci = np.empty(m, dtype=np.int64)
    gi = np.empty(m, dtype=np.int64)
    p = 0
    for c in range(ang.shape[0]):
        b = min(int((ang[c] + np.pi) / width), n_bins - 1)
        for k in range(bounds.shape[0]):
            right = bounds[k, 0]
            span = (bounds[k, 1] - right) % n_bins + 2 * margin
            if (b - right + margin) % n_bins <= span:
                ci[p] = c
                gi[p] = k
                p += 1
    return ci[:p], gi[:p]


@njit(cache=True)
def match_classes(
    class_goals, class_ids, rights, lefts, goals, px, py, c, s, n_bins, margin, next_id
):
    """Class ids of the gaps (step 4 of `local_planner`): a gap inherits the id of the
    previous cycle's class whose world-frame goal falls in its arc (+- `margin` bins),
    nearest goal angle first (ties: lower gap index, then lower class id); the others
    get new ids from `next_id`. Returns the ids, the gaps' world-frame goals (the
    classes of the next cycle) and the next free id."""
    g_n = goals.shape[0]
    ids = np.full(g_n, -1, dtype=np.int64)
    if class_goals.shape[0] > 0 and g_n > 0:
        g = points_to_robot(class_goals, px, py, c, s)
        ang = atan2_many(g[:, 1].copy(), g[:, 0].copy())
        bounds = np.empty((g_n, 2), dtype=np.int64)
        bounds[:, 0] = rights
        bounds[:, 1] = lefts
        ci, k = class_pairs(ang, bounds, n_bins, 2.0 * np.pi / n_bins, margin)
        m = ci.shape[0]
        if m > 0:
            diff = np.empty(m)
            cid = np.empty(m, dtype=np.int64)
            for q in range(m):
                dang = np.arctan2(goals[k[q], 1], goals[k[q], 0]) - ang[ci[q]]
                diff[q] = np.abs(np.arctan2(np.sin(dang), np.cos(dang)))
                cid[q] = class_ids[ci[q]]
            # order by (diff, gap index, class id): insertion sort, m is small
            order = np.arange(m)
            for a in range(1, m):
                q = order[a]
                b = a - 1
                while b >= 0:
                    r = order[b]
                    later = diff[r] > diff[q] or (
                        diff[r] == diff[q] and (k[r] > k[q] or (k[r] == k[q] and cid[r] > cid[q]))
                    )
                    if not later:
                        break
                    order[b + 1] = r
                    b -= 1
                order[b + 1] = q
            used = np.empty(m, dtype=np.int64)
            n_used = 0
            for a in range(m):
                q = order[a]
                kq = k[q]
                cq = cid[q]
                if ids[kq] >= 0:
                    continue
                taken = False
                for u in range(n_used):
                    if used[u] == cq:
                        taken = True
                        break
                if not taken:
                    ids[kq] = cq
                    used[n_used] = cq
                    n_used += 1
    for j in range(g_n):
        if ids[j] < 0:
            ids[j] = next_id
            next_id += 1
    return ids, points_to_world(goals, px, py, c, s), next_id


@njit(cache=True)
def seed_gap_bands(bands, n, goals, spacing):
    """Gap seeds (rows 1..): straight lines from the robot to each gap goal."""
    P = bands.shape[1]
    for g in range(goals.shape[0]):
        gx = goals[g, 0]
        gy = goals[g, 1]
        cnt = np.int64(np.ceil(np.hypot(gx, gy) / spacing - 1e-9)) + 1
        cnt = min(max(cnt, 2), P)
        for q in range(P):
            f = min(q / (cnt - 1.0), 1.0)
            bands[g + 1, q, 0] = f * gx
            bands[g + 1, q, 1] = f * gy
        n[g + 1] = cnt


@njit(cache=True)
def world_poses(bands, th, x0, y0, yaw, c, s):
    """(C, P, 3) world poses of robot-frame bands with headings `th` (rel. to yaw)."""
    C, P = th.shape
    out = np.empty((C, P, 3))
    for k in range(C):
        for i in range(P):
            x = bands[k, i, 0]
            y = bands[k, i, 1]
            out[k, i, 0] = x0 + c * x - s * y
            out[k, i, 1] = y0 + s * x + c * y
            out[k, i, 2] = yaw + th[k, i]
    return out


@njit(cache=True)
def interp(x, xp, fp):
    """np.interp for increasing `x` inside [xp[0], xp[-1]], with numpy's arithmetic
    (the segment with xp[j] <= x < xp[j + 1], exact at the knots)."""
    out = np.empty(x.shape[0])
    m = xp.shape[0]
    j = 0
    for i in range(x.shape[0]):
        v = x[i]
        while j + 1 < m and xp[j + 1] <= v:
            j += 1
        if j == m - 1 or xp[j] == v:
            out[i] = fp[j]
            continue
        slope = (fp[j + 1] - fp[j]) / (xp[j + 1] - xp[j])
        r = slope * (v - xp[j]) + fp[j]
        if np.isnan(r):
            r = slope * (v - xp[j + 1]) + fp[j + 1]
            if np.isnan(r) and fp[j] == fp[j + 1]:
                r = fp[j]
        out[i] = r
    return out


@njit(cache=True)
def resample(poly, spacing, max_poses):
    """Poses evenly spaced along a polyline (first and last kept)."""
    m = poly.shape[0]
    cum = np.empty(m)
    cum[0] = 0.0
    for i in range(1, m):
        cum[i] = cum[i - 1] + np.hypot(poly[i, 0] - poly[i - 1, 0], poly[i, 1] - poly[i - 1, 1])
    length = cum[m - 1]
    count = min(max(int(np.ceil(length / spacing - 1e-9)) + 1, 2), max_poses)
    # np.linspace(0, length, count)
    s = np.zeros(count)
    if count > 1:
        step = length / (count - 1)
        for q in range(count):
            s[q] = q * step
        s[count - 1] = length
    out = np.empty((count, 2))
    out[:, 0] = interp(s, cum, poly[:, 0].copy())
    out[:, 1] = interp(s, cum, poly[:, 1].copy())
    return out


@njit(cache=True)
def cut_at_radius(path_r, radius, k):
    """The prefix of a robot-frame polyline inside the circle, ended on the circle;
    `k`: the index of its first point at least `radius` from the origin, -1 if none."""
    if k < 0:
        return path_r
    if k == 0:
        return path_r[:1] * (radius / max(np.hypot(path_r[0, 0], path_r[0, 1]), 1e-9))
    ax = path_r[k - 1, 0]
    ay = path_r[k - 1, 1]
    dx = path_r[k, 0] - ax
    dy = path_r[k, 1] - ay
    # the point where the segment a-b crosses the circle
    qa = dx * dx + dy * dy
    qb = 2.0 * (ax * dx + ay * dy)
    qc = (ax * ax + ay * ay) - radius * radius
    t = (-qb + np.sqrt(max(qb * qb - 4 * qa * qc, 0.0))) / (2 * qa) if qa > 0 else 0.0
    f = min(max(t, 0.0), 1.0)
    out = path_r[: k + 1].copy()
    out[k, 0] = ax + f * dx
    out[k, 1] = ay + f * dy
    return out


@njit(cache=True)
def global_seed(path, has_path, px, py, c, s, gx, gy, radius):
    """Seed polyline of the global-plan class (robot frame, cut at the egocircle) and the
    index of the path point nearest the robot (-1 without a path: the straight line to
    the goal)."""
    if not has_path:
        dx = gx - px
        dy = gy - py
        poly = np.zeros((2, 2))
        poly[1, 0] = c * dx + s * dy
        poly[1, 1] = -s * dx + c * dy
        k = -1
        for i in range(2):
            if np.hypot(poly[i, 0], poly[i, 1]) >= radius:
                k = i
                break
        return cut_at_radius(poly, radius, k), -1
    i_r, poly, cut = path_ahead(path, px, py, c, s, radius)
    if radius <= 0.0:
        cut = 0  # the robot itself lies outside such a circle
    return cut_at_radius(poly, radius, cut), i_r


@njit(cache=True)
def path_cost_to_go(ends_w, path, i_r, gx, gy):
    """Cost-to-go estimate of band ends without a field value: the distance to the
    nearest point of the path ahead of the robot (from 5 points before the robot's
    nearest one) plus the path length remaining from there; the distance to the goal
    without a path (`i_r` < 0)."""
    k_n = ends_w.shape[0]
    out = np.empty(k_n)
    if i_r < 0:
        for q in range(k_n):
            out[q] = np.hypot(ends_w[q, 0] - gx, ends_w[q, 1] - gy)
        return out
    m = path.shape[0]
    remaining = np.zeros(m)
    acc = 0.0
    for i in range(m - 2, -1, -1):
        acc += np.hypot(path[i + 1, 0] - path[i, 0], path[i + 1, 1] - path[i, 1])
        remaining[i] = acc
    lo = max(i_r - 5, 0)
    for q in range(k_n):
        best = np.inf
        j = lo
        for i in range(lo, m):
            d = np.hypot(ends_w[q, 0] - path[i, 0], ends_w[q, 1] - path[i, 1])
            if d < best:
                best = d
                j = i
        out[q] = best + remaining[j]
    return out


@njit(cache=True)
def command(band, n, dt0, v0, w0, turn_dir, cfg):
    """(v, w, turn direction) following the band's first segment (step 6 of
    `local_planner`): the arc from the robot, tangent to its heading, through pose 1,
    run in that segment's time step and scaled to the limits; a band leaving behind the
    robot turns it in place, keeping the turning direction while the target stays
    roughly behind."""
    max_v = cfg[MAX_V]
    max_w = cfg[MAX_W]
    x1 = band[1, 0]
    y1 = band[1, 1]
    chord = np.hypot(x1, y1)
    if chord < 1e-6:
        return 0.0, 0.0, turn_dir
    phi = np.arctan2(y1, x1)
    # Heading to a point a little ahead on the band, robust to the optimiser
    # nudging pose 1 around when an obstacle is close.
    k = n - 1
    for i in range(n):
        if np.hypot(band[i, 0], band[i, 1]) >= cfg[TURN_LOOKAHEAD]:
            k = i
            break
    ahead = np.arctan2(band[k, 1], band[k, 0])
    if abs(ahead) > 0.5 * np.pi:
        if turn_dir != 0 and abs(ahead) > 0.75 * np.pi:
            direction = turn_dir
        else:
            direction = 1 if ahead > 0 else -1
        return 0.0, direction * max_w, direction
    arc = chord if abs(phi) < 1e-6 else chord * phi / np.sin(phi)
    v = arc / max(dt0, 1e-3)
    w = 2.0 * phi / max(dt0, 1e-3)
    # keep the curvature while meeting the limits
    scale = min(1.0, max_v / max(v, 1e-9), max_w / max(abs(w), 1e-9))
    period = cfg[PERIOD]
    v_hi = max(v0, 0.0) + cfg[ACC_V] * period
    if v * scale > v_hi:
        scale = v_hi / v
    # Slow down in sharp turns: the 60 deg sensor has not seen where a tight arc goes.
    v_turn = max_v * max(cfg[TURN_SPEED_FLOOR], 1.0 - abs(w * scale) / max_w)
    if v * scale > v_turn:
        scale = v_turn / v
    # A turn rate the robot cannot reach within one cycle would leave it on a
    # wider arc than the band's: slow down instead, keeping the curvature.
    w_lo = w0 - cfg[ACC_W] * period
    w_hi = w0 + cfg[ACC_W] * period
    ws = w * scale
    if ws > w_hi > 0.0:
        scale *= w_hi / ws
    elif ws < w_lo < 0.0:
        scale *= w_lo / ws
    return v * scale, w * scale, 0


@njit(cache=True)
def cycle(
    t, px, py, yaw, c, s, v0, w0, gx, gy,
    ego_r, ego_xy, static_r, static_xy,
    path, has_path, field, fox, foy, fres, fnx, fny, use_field,
    class_goals, class_ids, current, last_switch, next_id, turn_dir,
    cfg, max_bins, max_poses, iters, feasibility_poses, margin,
):  # fmt: skip
    """One local-planning cycle (module docstring). The egocircle's stored points and
    its static layer (zero slots per bin when there is none) come as their arrays;
    `current` is the followed class id (-1: none), `use_field` says whether `field` (the global planner's navigation
    function on an fnx x fny grid at origin fox, foy and resolution fres) may be read.

    Returns (outcome, v, w, hit, best, blocked, switched, was_following, poses per
    candidate, world poses (C, P, 3), scores (3, C: selection costs, raw costs,
    clearance), gaps as (G, 4) ints (left, right, goal bin, kind) and (G, 6) floats
    (goal, left point, right point), class ids per candidate, and the new state:
    class goals, class ids, current, last switch, next id, turn direction)."""
    radius = cfg[RADIUS]
    n_bins = ego_r.shape[0]
    has_static = static_r.shape[1] > 0
    dx = gx - px
    dy = gy - py
    # --- goal reached: nothing planned, state kept
    if np.hypot(c * dx + s * dy, -s * dx + c * dy) <= cfg[GOAL_TOL]:
        ei = np.zeros(0, dtype=np.int64)
        return (
            GOAL_REACHED, 0.0, 0.0, -1, -1, False, False, False,
            ei, np.zeros((0, max_poses, 3)), np.zeros((3, 0)),
            np.zeros((0, 4), dtype=np.int64), np.zeros((0, 6)), ei,
            class_goals, class_ids, current, last_switch, next_id, turn_dir,
        )  # fmt: skip

    # --- 1. gaps on the clipped egocircle ranges; the obstacle points inside d_LA
    ranges = np.empty(n_bins)
    any_inside = False
    for b in range(n_bins):
        r = ego_r[b, 0]
        if has_static and static_r[b, 0] < r:
            r = static_r[b, 0]
        if r > radius:
            r = radius
        ranges[b] = r
        if r < radius:
            any_inside = True
    if any_inside:
        lefts, rights, goal_bins, kinds, goals, left_pts, right_pts = _find(
            ranges, radius, cfg[ROBOT_RADIUS], max_bins
        )
    else:
        ei = np.zeros(0, dtype=np.int64)
        lefts, rights, goal_bins, kinds = ei, ei.copy(), ei.copy(), ei.copy()
        goals, left_pts, right_pts = np.zeros((0, 2)), np.zeros((0, 2)), np.zeros((0, 2))
    pts = _gather(ego_xy, ego_r, static_xy, static_r, radius)
    half = radius + 1.0
    cell = cfg[HASH_CELL]
    sorted_pts, start, hnx = _teb.build_hash(pts, half, cell)

    # --- 2. seeds (row 0: global-plan class, then one per gap) and class ids
    gseed, i_r = global_seed(path, has_path, px, py, c, s, gx, gy, radius)
    ids, new_goals_w, next_id = match_classes(
        class_goals, class_ids, rights, lefts, goals, px, py, c, s, n_bins, margin, next_id
    )
    g_n = goals.shape[0]
    C = 1 + g_n
    classes = np.empty(C, dtype=np.int64)
    classes[0] = 0
    classes[1:] = ids
    bands = np.zeros((C, max_poses, 2))
    n = np.zeros(C, dtype=np.int64)
    ns = gseed.shape[0]
    if ns < 2 or np.hypot(gseed[ns - 1, 0] - gseed[0, 0], gseed[ns - 1, 1] - gseed[0, 1]) < 1e-6:
        gseed = np.zeros((2, 2))
        gseed[1, 0] = 1e-3
    band = resample(gseed, cfg[SPACING], max_poses)
    bands[0, : band.shape[0]] = band
    n[0] = band.shape[0]
    if g_n > 0:
        seed_gap_bands(bands, n, goals, cfg[SPACING])
    d_min = cfg[D_MIN]
    d_inf = cfg[D_INF]
    _teb.optimise(
        bands, n, sorted_pts, start, hnx, half, cell, radius, iters,
        cfg[W_TIME], cfg[W_OBST], cfg[W_INFL], cfg[W_NH], cfg[MAX_V], d_min, d_inf, cfg[MAX_STEP],
    )  # fmt: skip
    T, obst, infl, clear, dts, th = _teb.evaluate(
        bands, n, sorted_pts, start, hnx, half, cell,
        v0, cfg[MAX_V], cfg[MAX_W], cfg[ACC_V], d_min, d_inf, cfg[W_OBST], cfg[W_INFL],
    )  # fmt: skip
    world = world_poses(bands, th, px, py, yaw, c, s)

    # --- 3. cost = time + obstacle costs + cost-to-go relative to the best-placed end
    ends_w = np.empty((C, 2))
    for k in range(C):
        ends_w[k, 0] = world[k, n[k] - 1, 0]
        ends_w[k, 1] = world[k, n[k] - 1, 1]
    if use_field:
        ctg = _numba_search.field_at(ends_w, field, fox, foy, fres, fnx, fny)
        n_off = 0
        for k in range(C):
            if not np.isfinite(ctg[k]):
                n_off += 1
        if n_off > 0:
            off_w = np.empty((n_off, 2))
            q = 0
            for k in range(C):
                if not np.isfinite(ctg[k]):
                    off_w[q] = ends_w[k]
                    q += 1
            est = path_cost_to_go(off_w, path, i_r, gx, gy)
            q = 0
            for k in range(C):
                if not np.isfinite(ctg[k]):
                    ctg[k] = est[q] + cfg[UNREACHABLE]
                    q += 1
    else:
        ctg = path_cost_to_go(ends_w, path, i_r, gx, gy)
    lowest = np.inf
    finite = False
    for k in range(C):
        if np.isfinite(ctg[k]):
            finite = True
        if ctg[k] < lowest:
            lowest = ctg[k]
    raw = np.empty(C)
    for k in range(C):
        rel = ctg[k] - lowest if finite else ctg[k]
        raw[k] = T[k] + cfg[OBST_SCALE] * (obst[k] + infl[k]) + rel / cfg[MAX_V]

    # --- 4. selection (TEB homotopy-class planner)
    costs = raw.copy()
    cur_idx = -1
    if current >= 0:
        for k in range(C):
            if classes[k] == current:
                cur_idx = k
                break
    if cur_idx >= 0:
        costs[cur_idx] *= cfg[HYSTERESIS]
    costs[0] *= cfg[PREFER_INITIAL]
    best = np.argmin(costs)
    blocked = False
    if cur_idx >= 0 and best != cur_idx and t - last_switch < cfg[BLOCKING]:
        best = cur_idx
        blocked = True
    switched = classes[best] != current
    if switched:
        last_switch = t
    was_following = current >= 0
    current = classes[best]

    # --- 5. feasibility of the winner's first poses; 6. the command
    hit = _teb.first_collision(
        bands[best, : n[best]],
        feasibility_poses,
        sorted_pts,
        start,
        hnx,
        half,
        cell,
        cfg[FOOTPRINT],
    )
    v = 0.0
    w = 0.0
    if hit >= 0:  # reset: forget the classes and the followed one
        outcome = INFEASIBLE
        new_goals_w = np.zeros((0, 2))
        ids = np.zeros(0, dtype=np.int64)
        current = -1
        last_switch = -np.inf
        turn_dir = 0
    else:
        outcome = FEASIBLE
        v, w, turn_dir = command(bands[best], n[best], dts[best, 0], v0, w0, turn_dir, cfg)
    # the arrays of the result, packed: each boxed array costs about a microsecond
    scores = np.empty((3, C))
    scores[0] = costs
    scores[1] = raw
    scores[2] = clear
    gap_i = np.empty((g_n, 4), dtype=np.int64)
    gap_f = np.empty((g_n, 6))
    for g in range(g_n):
        gap_i[g, 0] = lefts[g]
        gap_i[g, 1] = rights[g]
        gap_i[g, 2] = goal_bins[g]
        gap_i[g, 3] = kinds[g]
        gap_f[g, 0:2] = goals[g]
        gap_f[g, 2:4] = left_pts[g]
        gap_f[g, 4:6] = right_pts[g]
    return (
        outcome, v, w, hit, best, blocked, switched, was_following,
        n, world, scores, gap_i, gap_f, classes,
        new_goals_w, ids, current, last_switch, next_id, turn_dir,
    )  # fmt: skip
