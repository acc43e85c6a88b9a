"""Exact equivalence of the local planner's obstacle-lookup, band and gap kernels with
the plain algorithms they stand in for: the reference implementations below scan every
point of every ring, solve with freshly allocated arrays and inflate bin by bin. The
kernels must return the same doubles (==), nearest points of exact ties included, on
random and degenerate inputs (no points, points outside the hash square, queries
outside it, a look-up radius below one cell, duplicated and equidistant points)."""

import numpy as np
import pytest
from numba import njit

from navtuner_cli.nav import _teb
from navtuner_cli.nav.gaps import inflate


@njit
def ref_build_hash(pts, half, cell):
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


@njit
def ref_nearest(x, y, sorted_pts, start, nx, half, cell, max_d):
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
        if best <= (k * cell) * (k * cell):
            break
    return np.sqrt(best), bx, by


@njit
def ref_thomas(diag, off, rhs):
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


@njit
def ref_optimise(
    bands, n, sorted_pts, start, nx, half, cell, radius, iters,
    w_time, w_obst, w_infl, w_nh, v_max, d_min, d_infl, max_step,
):  # fmt: skip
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
                d, qx, qy = ref_nearest(px, py, sorted_pts, start, nx, half, cell, reach)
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
            dx = ref_thomas(hx, -k_el, gx)
            dy = ref_thomas(hy, -k_el, gy)
            for j in range(m):
                i = j + 1
                s = np.sqrt(dx[j] * dx[j] + dy[j] * dy[j])
                f = 1.0 if s <= max_step else max_step / s
                x = bands[c, i, 0] + f * dx[j]
                y = bands[c, i, 1] + f * dy[j]
                r = np.sqrt(x * x + y * y)
                if r > radius:
                    x *= radius / r
                    y *= radius / r
                bands[c, i, 0] = x
                bands[c, i, 1] = y


@njit
def ref_evaluate(
    bands, n, sorted_pts, start, nx, half, cell,
    v0, v_max, w_max, acc_v, d_min, d_infl, w_obst, w_infl,
):  # fmt: skip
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
            d, _, _ = ref_nearest(
                bands[c, i, 0], bands[c, i, 1], sorted_pts, start, nx, half, cell, reach
            )
            if i > 0:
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
            d, _, _ = ref_nearest(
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


@njit
def ref_first_collision(band, count, sorted_pts, start, nx, half, cell, robot_radius):
    last = min(count, band.shape[0] - 1)
    for i in range(last + 1):
        d, _, _ = ref_nearest(
            band[i, 0], band[i, 1], sorted_pts, start, nx, half, cell, robot_radius
        )
        if d < robot_radius:
            return i
        if i < last:
            sx = band[i + 1, 0] - band[i, 0]
            sy = band[i + 1, 1] - band[i, 1]
            s = np.sqrt(sx * sx + sy * sy)
            k = int(s / robot_radius)
            for q in range(1, k + 1):
                f = q / (k + 1.0)
                d, _, _ = ref_nearest(
                    band[i, 0] + f * sx, band[i, 1] + f * sy,
                    sorted_pts, start, nx, half, cell, robot_radius,
                )  # fmt: skip
                if d < robot_radius:
                    return i + 1
    return -1


@njit
def ref_inflate(ranges, radius, inflation):
    n = ranges.shape[0]
    width = 2.0 * np.pi / n
    out = ranges.copy()
    r2 = inflation * inflation
    hmax = 0
    for i in range(n):
        d = ranges[i]
        if inflation < d < radius:
            h = int(np.arcsin(inflation / d) / width) + 1
            if h > hmax:
                hmax = h
    sin_t = np.empty(2 * hmax + 1)
    cos_t = np.empty(2 * hmax + 1)
    for q in range(-hmax, hmax + 1):
        delta = q * width
        sin_t[q + hmax] = np.sin(delta)
        cos_t[q + hmax] = np.cos(delta)
    for i in range(n):
        d = ranges[i]
        if d >= radius:
            continue
        if d <= inflation:
            h = n // 4
            j = (i - h) % n
            for _ in range(2 * h + 1):
                out[j] = 0.0
                j += 1
                if j == n:
                    j = 0
            continue
        half = np.arcsin(inflation / d)
        h = int(half / width) + 1
        bound = d - inflation - 1e-9
        j = (i - h) % n
        for q in range(-h, h + 1):
            cur = out[j]
            if cur > bound:
                sd = d * sin_t[q + hmax]
                disc = r2 - sd * sd
                if disc >= 0.0:
                    t = d * cos_t[q + hmax] - np.sqrt(disc)
                    if t < 0.0:
                        t = 0.0
                    if t < cur:
                        out[j] = t
            j += 1
            if j == n:
                j = 0
    return out


def same(a, b):
    """Equal as doubles (NaN where NaN, signs of zeros included) and of the same type."""
    if isinstance(a, tuple):
        return len(a) == len(b) and all(same(x, y) for x, y in zip(a, b, strict=True))
    a, b = np.asarray(a), np.asarray(b)
    return (
        a.shape == b.shape
        and a.dtype == b.dtype
        and np.array_equal(a, b, equal_nan=True)
        and bool((np.signbit(a) == np.signbit(b)).all())
    )


def wall_points(rng, n_walls=12, radius=3.0):
    """Egocircle-like points: dense runs along random segments and arcs, some duplicated."""
    pts = []
    for _ in range(n_walls):
        c = rng.uniform(-radius, radius, 2)
        if rng.random() < 0.5:
            e = c + rng.uniform(-1.5, 1.5, 2)
            t = rng.random(rng.integers(5, 80))[:, None]
            pts.append(c + t * (e - c))
        else:
            a = rng.uniform(-np.pi, np.pi, rng.integers(5, 60))
            pts.append(c + rng.uniform(0.1, 0.6) * np.column_stack([np.cos(a), np.sin(a)]))
    p = np.concatenate(pts)
    p = np.concatenate([p, p[rng.integers(0, len(p), len(p) // 20)]])  # duplicates
    return np.ascontiguousarray(p[rng.permutation(len(p))])


def tie_points():
    """Points at exactly equal squared distances from the origin (dyadic 3-4-5 triangles,
    mirrored), points on cell boundaries and points outside the hash square."""
    base = [
        (a * u, b * v)
        for a, b in ((3, 4), (4, 3), (5, 0), (0, 5))
        for u in (1, -1)
        for v in (1, -1)
    ]
    p = [np.array(base, dtype=float) * s for s in (0.0625, 0.125, 0.25)]
    p.append(np.array([[0.25, 0.0], [0.0, 0.25], [-0.25, 0.0], [0.0, -0.25], [0.5, 0.5]]))
    p.append(np.array([[9.0, 0.0], [-9.0, 1.0], [0.5, 12.0], [-4.5, -4.5], [4.0, 4.0]]))
    return np.ascontiguousarray(np.concatenate(p))


def queries(rng, radius=3.0):
    grid = np.array([[x, y] for x in (-0.5, -0.25, 0.0, 0.25, 0.5) for y in (-0.25, 0.0, 0.25)])
    far = np.array([[4.0, 0.0], [-4.0, -4.0], [3.99, 3.99], [-4.3, 0.1], [0.1, 7.0]])
    return np.concatenate([rng.uniform(-radius, radius, (300, 2)), grid, far])


HASHES = [(4.0, 0.25), (4.0, 0.4), (2.0, 0.1), (6.5, 0.25)]


def point_sets(rng):
    yield np.zeros((0, 2))
    yield np.array([[0.3, -0.2]])
    yield tie_points()
    yield tie_points()[:-10]  # only the tied rings: the nearest is always tied
    for _ in range(4):
        yield wall_points(rng)
    yield rng.uniform(-6.0, 6.0, (400, 2))  # many outside the smaller squares


@pytest.mark.parametrize("half,cell", HASHES)
def test_build_hash_and_nearest_equal_the_plain_ring_search(half, cell):
    rng = np.random.default_rng(5)
    n_found = n_ties = 0
    for pts in point_sets(rng):
        tables = _teb.build_hash(pts, half, cell)
        assert same(tables[:2], ref_build_hash(pts, half, cell)[:2])
        assert tables[2] == ref_build_hash(pts, half, cell)[2]
        bb = _teb.cell_bounds(*tables)
        for x, y in queries(rng):
            for max_d in (0.05, 0.21, cell, 1.21, 2.0):
                want = ref_nearest(x, y, *tables, half, cell, max_d)
                assert same(_teb.nearest(x, y, *tables, half, cell, max_d), want)
                assert same(_teb.nearest_in(x, y, *tables, half, cell, max_d, bb), want)
                n_found += want[0] < max_d
        # exact ties between distinct points: the first in the reference's scan order wins
        for x, y in ((0.0, 0.0), (0.25, 0.0), (0.0, -0.5)):
            want = ref_nearest(x, y, *tables, half, cell, 2.0)
            assert same(_teb.nearest_in(x, y, *tables, half, cell, 2.0, bb), want)
            d2 = (pts[:, 0] - x) ** 2 + (pts[:, 1] - y) ** 2
            tied = np.unique(pts[d2 == want[0] ** 2], axis=0)
            n_ties += len(tied) > 1
    assert n_found > 1000 and n_ties > 0


def test_nearest_from_a_nan_or_infinite_query_finds_nothing():
    rng = np.random.default_rng(9)
    pts = wall_points(rng)
    pts[3] = np.nan  # a NaN point is never the nearest either
    tables = _teb.build_hash(pts, 4.0, 0.25)
    bb = _teb.cell_bounds(*tables)
    for x, y in ((np.nan, 0.0), (0.0, np.nan), (np.inf, 0.0), (-np.inf, 1.0), (0.0, -np.inf)):
        for max_d in (0.21, 1.21):
            want = (np.sqrt(max_d * max_d), np.nan, np.nan)
            assert same(_teb.nearest(x, y, *tables, 4.0, 0.25, max_d), want)
            assert same(_teb.nearest_in(x, y, *tables, 4.0, 0.25, max_d, bb), want)
    for x, y in rng.uniform(-3.0, 3.0, (300, 2)):
        want = ref_nearest(x, y, *tables, 4.0, 0.25, 1.21)
        assert same(_teb.nearest_in(x, y, *tables, 4.0, 0.25, 1.21, bb), want)


def test_two_queries_in_one_cell_equal_two_lookups():
    rng = np.random.default_rng(13)
    half, cell = 4.0, 0.25
    n_ties = 0
    for pts in list(point_sets(rng))[1:]:
        tables = _teb.build_hash(pts, half, cell)
        bb = _teb.cell_bounds(*tables)
        sorted_pts = tables[0]
        # random pairs and dyadic pairs around the tie points' centre
        pairs = [(0.0, 0.0, 0.0625, 0.0), (0.0, 0.0, 0.0, 0.125), (0.125, 0.0625, 0.0, 0.0)]
        for x, y in rng.uniform(-3.0, 3.0, (150, 2)):
            pairs.append((x, y, x + rng.uniform(-0.1, 0.1), y + rng.uniform(-0.1, 0.1)))
        for xa, ya, xb, yb in pairs:
            cx, cy = int((xa + half) / cell), int((ya + half) / cell)
            if (int((xb + half) / cell), int((yb + half) / cell)) != (cx, cy):
                continue
            for max_d in (0.21, 0.387, 1.21):
                got = _teb._pair(xa, ya, xb, yb, sorted_pts, tables[1], tables[2], cx, cy,
                                 cell, max_d, bb)  # fmt: skip
                for (x, y), best, q in (((xa, ya), got[0], got[1]), ((xb, yb), got[2], got[3])):
                    want = ref_nearest(x, y, *tables, half, cell, max_d)
                    pt = sorted_pts[q] if q >= 0 else (np.nan, np.nan)
                    assert same((np.sqrt(best), pt[0], pt[1]), want)
                    d2 = (pts[:, 0] - x) ** 2 + (pts[:, 1] - y) ** 2
                    n_ties += len(np.unique(pts[d2 == want[0] ** 2], axis=0)) > 1
    assert n_ties > 0


def random_bands(rng, C=6, P=40, radius=3.0):
    """Random-walk bands from the robot (pose 0 at the origin) with 0.15 m spacing,
    n in 0..P (including bands without interior poses)."""
    bands = np.zeros((C, P, 2))
    n = rng.integers(0, P + 1, C)
    n[:3] = (0, 2, P)
    for c in range(C):
        heading = rng.uniform(-np.pi, np.pi)
        for i in range(1, n[c]):
            heading += rng.normal(0.0, 0.3)
            p = bands[c, i - 1] + 0.15 * np.array([np.cos(heading), np.sin(heading)])
            r = np.hypot(*p)
            bands[c, i] = p if r <= radius else p * radius / r
    if C > 4:
        bands[4, : n[4]] = np.round(bands[4, : n[4]] * 4.0) / 4.0  # on cell corners
    return bands, n.astype(np.int64)


OPT_ARGS = [
    # radius, iters, w_time, w_obst, w_infl, w_nh, v_max, d_min, d_infl, max_step
    (3.0, 6, 1.0, 50.0, 1.0, 2.0, 0.5, 0.21, 0.2, 0.25),
    (3.0, 6, 1.0, 50.0, 1.0, 2.0, 0.5, 0.387, 0.377, 0.25),
    (2.0, 3, 1.0, 10.0, 5.0, 1.0, 0.5, 0.1, 1.6, 0.25),
]


@pytest.mark.parametrize("args", OPT_ARGS)
def test_optimise_and_evaluate_equal_the_reference(args):
    rng = np.random.default_rng(17)
    half, cell = 4.0, 0.25
    for trial in range(8):
        pts = [np.zeros((0, 2)), tie_points()][trial] if trial < 2 else wall_points(rng)
        tables = _teb.build_hash(pts, half, cell)
        bands, n = random_bands(rng)
        if trial == 1:  # dyadic poses among dyadic, mirrored points: exactly tied nearest points
            bands = np.round(bands * 16.0) / 16.0
        got, want = bands.copy(), bands.copy()
        _teb.optimise(got, n, *tables, half, cell, *args)
        ref_optimise(want, n, *tables, half, cell, *args)
        assert same(got, want)
        d_min, d_infl = args[7], args[8]
        for v0 in (0.0, 0.3):
            ev = (v0, 0.5, 1.5, 1.0, d_min, d_infl, 50.0, 1.0)
            assert same(
                _teb.evaluate(got, n, *tables, half, cell, *ev),
                ref_evaluate(got, n, *tables, half, cell, *ev),
            )


def test_first_collision_equals_the_reference():
    rng = np.random.default_rng(23)
    half, cell = 4.0, 0.25
    hits = 0
    for trial in range(8):
        pts = wall_points(rng, n_walls=20) if trial else np.zeros((0, 2))
        tables = _teb.build_hash(pts, half, cell)
        bands, n = random_bands(rng)
        bands[:, :, :] *= 1.0 + trial % 3  # wider pose spacing: intermediate checks
        for c in range(bands.shape[0]):
            for count in (0, 1, 5, 20):
                for rr in (0.197, 0.3):
                    want = ref_first_collision(bands[c, : n[c]], count, *tables, half, cell, rr)
                    got = _teb.first_collision(bands[c, : n[c]], count, *tables, half, cell, rr)
                    assert got == want
                    hits += want >= 0
    assert hits > 0


def test_inflate_equals_the_reference():
    rng = np.random.default_rng(3)
    for n in (1, 2, 3, 8, 64, 512, 1024):  # n <= 2: windows wrap around the circle twice
        for _ in range(12):
            r = rng.uniform(0.05, 4.0, n)
            r[rng.random(n) < 0.4] = 3.0  # free bins
            r = np.minimum(r, 3.0)
            for inflation in (0.0, 0.177, 0.4, 1.0):
                assert same(inflate(r, 3.0, inflation), ref_inflate(r, 3.0, inflation))
    for r in (np.full(512, 3.0), np.full(512, 0.1), np.full(512, 1.0), np.full(4, 0.5)):
        assert same(inflate(r, 3.0, 0.177), ref_inflate(r, 3.0, 0.177))
