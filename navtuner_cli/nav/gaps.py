"""Gap detection on the egocircle (REFERENCE section 1, egoTEB / "potential gap" style).

`find_gaps(ranges, radius, inflation)` takes the per-bin egocircle ranges
clipped at the radius d_LA and returns the navigable gaps, each the seed of one
candidate trajectory (a homotopy class) of the local planner.

1. Inflate in polar space: every bin with an obstacle at range d occludes the
   bins within an angular half-width asin(inflation / d); the inflated range of
   such a bin is where its ray first meets the disk of radius `inflation`
   around the obstacle point (0 when the robot is already inside the disk).
   Along a bin's ray the robot centre can therefore travel up to the inflated
   range keeping `inflation` clearance from every egocircle point.
2. Scan around the circle. A gap side lies between neighbouring bins where the
   inflated range changes to or from the radius value (free bins read exactly
   the radius) or jumps by at least 2 x `inflation`. These events cut the circle
   into arcs.
3. An arc is open if it is free, or if it is a pocket: deeper than its
   neighbours on both sides (each side is a jump up into the arc or a free
   neighbour, but not free on both sides, which is an obstacle between two free
   arcs). Neighbouring open arcs (a pocket next to free space) merge into one gap.
   A gap wider than `max_width` (default pi/2) is split into equal parts, so
   that an isolated obstacle yields candidates passing it on either side rather
   than one goal behind the robot (potential gap cuts its circle at the rear
   for the same reason).
4. The gap's local goal lies along the bin of largest inflated range inside it
   (the middle of the longest run of such bins), half an inflation radius short
   of that range: inside the radius and at least `inflation` from both sides.

Bins are counted counter-clockwise (increasing angle): a gap runs from its
`right` bin to its `left` bin, as seen by a robot facing it. A circle without any
obstacle inside the radius has no sides and yields no gap (the planner's
global-plan candidate covers open space). Smaller radii clip far structure to
free space, so they yield fewer, nearer gaps.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from numba import njit


@dataclass
class Gap:
    left: int  # last bin of the gap, counter-clockwise
    right: int  # first bin of the gap
    goal: np.ndarray  # (2,) local goal, robot frame [m]
    goal_bin: int = -1
    left_point: np.ndarray = field(default_factory=lambda: np.zeros(2))  # side obstacle [m]
    right_point: np.ndarray = field(default_factory=lambda: np.zeros(2))
    kind: str = "free"  # free | pocket | merged
    n_bins: int = 512

    @property
    def width(self) -> int:
        """Number of bins spanned."""
        return (self.left - self.right) % self.n_bins + 1

    def contains(self, b: int, margin: int = 0) -> bool:
        """Whether bin `b` lies in the gap's arc widened by `margin` bins on each side."""
        return (b - self.right + margin) % self.n_bins <= self.width - 1 + 2 * margin


@njit(cache=True)
def _shrink(out, sin_t, cos_t, d, r2):
    """out[k] = min(out[k], range where bin k's ray meets the disk of radius sqrt(r2)
    around a point at range d and angular offset with sine sin_t[k], cosine cos_t[k]).
    Where the ray misses the disk the root is NaN, which is never smaller."""
    for k in range(out.shape[0]):
        sd = d * sin_t[k]
        t = d * cos_t[k] - np.sqrt(r2 - sd * sd)
        if t < 0.0:
            t = 0.0
        cur = out[k]
        out[k] = t if t < cur else cur


@njit(cache=True)
def inflate(ranges, radius, inflation):
    """Polar inflation of clipped egocircle ranges by `inflation` [m] (module docstring).

    The result is the minimum over all candidates, so their order does not matter."""
    n = ranges.shape[0]
    width = 2.0 * np.pi / n
    out = ranges.copy()
    r2 = inflation * inflation
    # The widest occluded half-width decides how far the trig tables reach; the
    # tables hold exactly the values sin(q * width), cos(q * width) that the
    # per-offset evaluation would compute.
    hs = np.zeros(n, dtype=np.int64)
    hmax = 0
    for i in range(n):
        d = ranges[i]
        if inflation < d < radius:
            h = int(np.arcsin(inflation / d) / width) + 1
            hs[i] = h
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
            # The robot is inside this obstacle's disk: the whole half plane is blocked.
            h = n // 4
            j = (i - h) % n
            for _ in range(2 * h + 1):
                out[j] = 0.0
                j += 1
                if j == n:
                    j = 0
            continue
        h = hs[i]
        # bins i - h .. i + h, circularly, as at most two straight runs
        w = 2 * h + 1
        j = (i - h) % n
        q0 = hmax - h
        while w > 0:
            run = min(w, n - j)
            _shrink(out[j : j + run], sin_t[q0 : q0 + run], cos_t[q0 : q0 + run], d, r2)
            q0 += run
            w -= run
            j = 0
    return out


@njit(cache=True)
def _segment(inf, radius, inflation, max_bins):
    """Steps 2-4 of the module docstring on the inflated ranges: per gap its right
    bin, width [bins], kind (0 free, 1 pocket, 2 merged), goal bin and the inflated
    range there. Empty arrays when there is no gap."""
    n = inf.shape[0]
    none = np.zeros(0, dtype=np.int64)
    free = np.empty(n, dtype=np.bool_)
    for i in range(n):
        free[i] = inf[i] >= radius - 1e-9
    # event j: a side between bin j and bin j + 1
    events = np.empty(n, dtype=np.int64)
    m = 0
    for j in range(n):
        k = j + 1 if j + 1 < n else 0
        if free[j] != free[k] or (
            not free[j] and not free[k] and np.abs(inf[k] - inf[j]) >= 2.0 * inflation
        ):
            events[m] = j
            m += 1
    if m == 0:
        return none, none, none, none, np.zeros(0)
    starts = np.empty(m, dtype=np.int64)
    ends = np.empty(m, dtype=np.int64)
    kinds = np.empty(m, dtype=np.int64)
    is_open = np.zeros(m, dtype=np.bool_)
    n_open = 0
    for a in range(m):
        s = (events[a] + 1) % n
        e = events[(a + 1) % m]
        starts[a] = s
        ends[a] = e
        if free[s]:
            is_open[a] = True
            kinds[a] = 0
        else:
            ls = (s - 1) % n
            rs = (e + 1) % n
            left_ok = free[ls] or inf[ls] <= inf[s] - 2.0 * inflation
            right_ok = free[rs] or inf[rs] <= inf[e] - 2.0 * inflation
            is_open[a] = left_ok and right_ok and not (free[ls] and free[rs])
            kinds[a] = 1
        if is_open[a]:
            n_open += 1
    if n_open == 0:
        return none, none, none, none, np.zeros(0)
    # Runs of consecutive open arcs (circularly): (first arc, number of arcs).
    g_first = np.empty(m, dtype=np.int64)
    g_len = np.empty(m, dtype=np.int64)
    n_groups = 0
    full = n_open == m
    if full:
        g_first[0] = 0
        g_len[0] = m
        n_groups = 1
    else:
        first = 0
        while is_open[first]:
            first += 1
        cur = 0
        for q in range(m):
            a = (first + 1 + q) % m
            if is_open[a]:
                if cur == 0:
                    g_first[n_groups] = a
                cur += 1
            elif cur > 0:
                g_len[n_groups] = cur
                n_groups += 1
                cur = 0
        if cur > 0:
            g_len[n_groups] = cur
            n_groups += 1
    # Split wide groups into equal pieces (edges rounded as numpy's linspace + round).
    p_right = np.empty(n, dtype=np.int64)
    p_width = np.empty(n, dtype=np.int64)
    p_kind = np.empty(n, dtype=np.int64)
    n_pieces = 0
    for g in range(n_groups):
        a0 = g_first[g]
        right = starts[a0]
        if full:
            left = (right - 1) % n
        else:
            left = ends[(a0 + g_len[g] - 1) % m]
        width = (left - right) % n + 1
        kind = kinds[a0] if g_len[g] == 1 else 2
        parts = -(-width // max_bins)
        step = width / parts
        prev = 0
        for q in range(parts):
            nxt = width if q + 1 == parts else int(np.rint((q + 1) * step + 0.0))
            p_right[n_pieces] = (right + prev) % n
            p_width[n_pieces] = nxt - prev
            p_kind[n_pieces] = kind
            n_pieces += 1
            prev = nxt
    goal_bin = np.empty(n_pieces, dtype=np.int64)
    best_val = np.empty(n_pieces)
    for p in range(n_pieces):
        right = p_right[p]
        width = p_width[p]
        best = -np.inf
        for q in range(width):
            v = inf[(right + q) % n]
            if v > best:
                best = v
        # middle of the longest run of maximal bins
        run_start, run_len, best_start, best_len = 0, 0, 0, 0
        for q in range(width):
            if inf[(right + q) % n] >= best - 1e-9:
                if run_len == 0:
                    run_start = q
                run_len += 1
                if run_len > best_len:
                    best_start, best_len = run_start, run_len
            else:
                run_len = 0
        goal_bin[p] = (right + best_start + best_len // 2) % n
        best_val[p] = best
    return p_right[:n_pieces], p_width[:n_pieces], p_kind[:n_pieces], goal_bin, best_val


@njit(cache=True)
def _find(ranges, radius, inflation, max_bins):
    """`find_gaps` on clipped ranges, as arrays: left, right, goal bin, kind, goal (G, 2),
    left and right side points (G, 2)."""
    n = ranges.shape[0]
    inf = inflate(ranges, radius, inflation)
    rights, widths, kinds, goal_bins, bests = _segment(inf, radius, inflation, max_bins)
    g = rights.shape[0]
    lefts = np.empty(g, dtype=np.int64)
    goals = np.empty((g, 2))
    left_pts = np.empty((g, 2))
    right_pts = np.empty((g, 2))
    for k in range(g):
        lefts[k] = (rights[k] + widths[k] - 1) % n
        ang = -np.pi + (goal_bins[k] + 0.5) * 2.0 * np.pi / n
        dist = max(bests[k] - 0.5 * inflation, 0.0)
        goals[k, 0] = dist * np.cos(ang)
        goals[k, 1] = dist * np.sin(ang)
        # the obstacle points just outside each side
        b = (lefts[k] + 1) % n
        a = -np.pi + (b + 0.5) * 2.0 * np.pi / n
        left_pts[k, 0] = ranges[b] * np.cos(a)
        left_pts[k, 1] = ranges[b] * np.sin(a)
        b = (rights[k] - 1) % n
        a = -np.pi + (b + 0.5) * 2.0 * np.pi / n
        right_pts[k, 0] = ranges[b] * np.cos(a)
        right_pts[k, 1] = ranges[b] * np.sin(a)
    return lefts, rights, goal_bins, kinds, goals, left_pts, right_pts


_KINDS = ("free", "pocket", "merged")


def find_gaps(
    ranges: np.ndarray, radius: float, inflation: float, max_width: float = 0.5 * np.pi
) -> list[Gap]:
    radius = float(radius)
    ranges = np.minimum(np.asarray(ranges, dtype=float), radius)
    n = ranges.shape[0]
    if not (ranges < radius).any():
        return []
    max_bins = max(int(round(max_width / (2.0 * np.pi / n))), 1)
    arrays = _find(np.ascontiguousarray(ranges), radius, float(inflation), max_bins)
    return gaps_from_arrays(*arrays, n)


def gaps_from_arrays(
    lefts, rights, goal_bins, kinds, goals, left_pts, right_pts, n_bins
) -> list[Gap]:
    """`Gap` objects from the arrays `_find` returns."""
    return [
        Gap(
            left=left,
            right=right,
            goal=goals[k],
            goal_bin=gb,
            left_point=left_pts[k],
            right_point=right_pts[k],
            kind=_KINDS[kind],
            n_bins=n_bins,
        )
        for k, (left, right, gb, kind) in enumerate(
            zip(lefts.tolist(), rights.tolist(), goal_bins.tolist(), kinds.tolist(), strict=True)
        )
    ]
