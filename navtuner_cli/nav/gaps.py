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
def inflate(ranges, radius, inflation):
    """Polar inflation of clipped egocircle ranges by `inflation` [m] (module docstring)."""
    n = ranges.shape[0]
    width = 2.0 * np.pi / n
    out = ranges.copy()
    r2 = inflation * inflation
    for i in range(n):
        d = ranges[i]
        if d >= radius:
            continue
        if d <= inflation:
            # The robot is inside this obstacle's disk: the whole half plane is blocked.
            h = n // 4
            for q in range(-h, h + 1):
                out[(i + q) % n] = 0.0
            continue
        half = np.arcsin(inflation / d)
        h = int(half / width) + 1
        for q in range(-h, h + 1):
            delta = q * width
            sd = d * np.sin(delta)
            disc = r2 - sd * sd
            if disc < 0.0:
                continue
            t = d * np.cos(delta) - np.sqrt(disc)
            if t < 0.0:
                t = 0.0
            j = (i + q) % n
            if t < out[j]:
                out[j] = t
    return out


def find_gaps(
    ranges: np.ndarray, radius: float, inflation: float, max_width: float = 0.5 * np.pi
) -> list[Gap]:
    ranges = np.minimum(np.asarray(ranges, dtype=float), float(radius))
    n = ranges.shape[0]
    if not np.any(ranges < radius):
        return []
    inf = inflate(np.ascontiguousarray(ranges), float(radius), float(inflation))
    free = inf >= radius - 1e-9
    nxt = np.roll(inf, -1)
    free_n = np.roll(free, -1)
    jump = np.abs(nxt - inf) >= 2.0 * inflation
    # event j: a side between bin j and bin j + 1
    events = np.flatnonzero((free != free_n) | (~free & ~free_n & jump))
    if events.size == 0:
        return []
    m = events.size
    starts = (events + 1) % n
    ends = np.roll(events, -1)  # last bin of each arc (inclusive)
    is_open = np.zeros(m, dtype=bool)
    kinds = []
    for a in range(m):
        s, e = starts[a], ends[a]
        if free[s]:
            is_open[a] = True
            kinds.append("free")
            continue
        ls, rs = (s - 1) % n, (e + 1) % n
        left_ok = free[ls] or inf[ls] <= inf[s] - 2.0 * inflation
        right_ok = free[rs] or inf[rs] <= inf[e] - 2.0 * inflation
        is_open[a] = left_ok and right_ok and not (free[ls] and free[rs])
        kinds.append("pocket")
    if not is_open.any():
        return []
    # Merge runs of consecutive open arcs (circularly).
    if is_open.all():
        groups = [list(range(m))]
        full = True
    else:
        full = False
        first = int(np.flatnonzero(~is_open)[0])
        order = [(first + 1 + q) % m for q in range(m)]
        groups, cur = [], []
        for a in order:
            if is_open[a]:
                cur.append(a)
            elif cur:
                groups.append(cur)
                cur = []
        if cur:
            groups.append(cur)
    max_bins = max(int(round(max_width / (2.0 * np.pi / n))), 1)
    pieces = []
    for g in groups:
        right = int(starts[g[0]])
        left = (right - 1) % n if full else int(ends[g[-1]])
        width = (left - right) % n + 1
        kind = kinds[g[0]] if len(g) == 1 else "merged"
        parts = -(-width // max_bins)
        edges = np.linspace(0, width, parts + 1).round().astype(int)
        for q in range(parts):
            pieces.append(((right + edges[q]) % n, edges[q + 1] - edges[q], kind))
    gaps = []
    for right, width, kind in pieces:
        left = (right + width - 1) % n
        bins = (right + np.arange(width)) % n
        vals = inf[bins]
        best = vals.max()
        at_max = vals >= best - 1e-9
        # middle of the longest run of maximal bins
        run_start, run_len, best_start, best_len = 0, 0, 0, 0
        for q in range(width):
            if at_max[q]:
                if run_len == 0:
                    run_start = q
                run_len += 1
                if run_len > best_len:
                    best_start, best_len = run_start, run_len
            else:
                run_len = 0
        gb = int(bins[best_start + best_len // 2])
        ang = -np.pi + (gb + 0.5) * 2.0 * np.pi / n
        dist = max(best - 0.5 * inflation, 0.0)
        goal = np.array([dist * np.cos(ang), dist * np.sin(ang)])
        gaps.append(
            Gap(
                left=int(left),
                right=int(right),
                goal=goal,
                goal_bin=gb,
                left_point=_point(ranges, (left + 1) % n, n),
                right_point=_point(ranges, (right - 1) % n, n),
                kind=kind,
                n_bins=n,
            )
        )
    return gaps


def _point(ranges: np.ndarray, b: int, n: int) -> np.ndarray:
    a = -np.pi + (b + 0.5) * 2.0 * np.pi / n
    return np.array([ranges[b] * np.cos(a), ranges[b] * np.sin(a)])
