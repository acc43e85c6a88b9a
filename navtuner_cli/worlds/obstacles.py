"""Random obstacles: validation of the obstacle spec, density regions, placement.

Placement is rejection sampling with a bounded number of tries. Candidates are
drawn only where the obstacle's footprint cannot touch a wall (cells of a
0.05 m sampling grid that clear every wall expanded by the footprint's half
size, a conservative test), so the tries are spent on the spacing rule:
centre-to-centre distance >= rho. With nonuniform placement every density
region has its own rho; two obstacles must be at least min(rho_a, rho_b) apart,
which is each region's rho for pairs inside one region. Obstacles also keep
`clearance` plus their own radius away from the start and goal.

Candidates are drawn in fixed-size batches (numpy, so the generator's draws
are those of the plain sampler) and judged in draw order by a compiled kernel,
accepting a candidate iff it clears every obstacle accepted before it: the
result is the sequential rejection sampler's, bit for bit, for a given
generator state.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numba import njit

from navtuner_cli.errors import NavTunerError
from navtuner_cli.spec import ObstacleSpec
from navtuner_cli.worlds import raster
from navtuner_cli.worlds.base import OBSTACLE_TYPES, RHO_VALUES, Obstacle
from navtuner_cli.worlds.grid import Grid

PLACEMENTS = ("uniform", "nonuniform")
SAMPLING_RESOLUTION = 0.05  # [m] grid of candidate centres
_BATCH = 256
# Squared distances this far (relative) from the squared spacing decide `hypot >= m`
# whatever the last-ulp rounding of either, so the kernel calls hypot only in between.
_SURELY_CLEAR = 1.0 + 1e-9
_SURELY_CLOSE = 1.0 - 1e-9


def validate_obstacles(spec: ObstacleSpec) -> None:
    """Refuse obstacle settings outside the study's ranges (one-line NavTunerError)."""
    if spec.placement not in PLACEMENTS:
        raise NavTunerError(
            f"obstacles.placement must be one of {', '.join(PLACEMENTS)}, got {spec.placement!r}"
        )
    if not any(np.isclose(spec.rho, r) for r in RHO_VALUES):
        raise NavTunerError(
            f"obstacles.rho must be one of {', '.join(str(r) for r in RHO_VALUES)}, got {spec.rho}"
        )
    if spec.count is not None and int(spec.count) < 0:
        raise NavTunerError(f"obstacles.count must be >= 0, got {spec.count}")
    if not 0.0 <= float(spec.fraction) <= 1.0:
        raise NavTunerError(f"obstacles.fraction must be in [0, 1], got {spec.fraction}")
    types = list(spec.types)
    if not types:
        raise NavTunerError("obstacles.types must name at least one obstacle type")
    for t in types:
        if t not in OBSTACLE_TYPES:
            raise NavTunerError(f"unknown obstacle type {t!r} (known: {', '.join(OBSTACLE_TYPES)})")
    if int(spec.regions) < 1:
        raise NavTunerError(f"obstacles.regions must be >= 1, got {spec.regions}")
    if int(spec.max_tries) < 1:
        raise NavTunerError(f"obstacles.max_tries must be >= 1, got {spec.max_tries}")
    if float(spec.clearance) < 0:
        raise NavTunerError(f"obstacles.clearance must be >= 0, got {spec.clearance}")


def requested_count(spec: ObstacleSpec, max_obstacles: int) -> int:
    if spec.count is not None:
        return int(spec.count)
    return int(round(float(spec.fraction) * int(max_obstacles)))


def canonical_rho(rho: float) -> float:
    return min(RHO_VALUES, key=lambda r: abs(r - rho))


def draw_region_rhos(spec: ObstacleSpec, rng: np.random.Generator) -> np.ndarray:
    """(regions, regions) rho per density region: one value (uniform) or drawn
    per region from the study's set (nonuniform)."""
    n = int(spec.regions)
    if spec.placement == "uniform":
        return np.full((n, n), canonical_rho(float(spec.rho)))
    return np.asarray(RHO_VALUES)[rng.integers(0, len(RHO_VALUES), size=(n, n))]


def region_index(x, y, area, shape) -> np.ndarray:
    """Flat region index (row-major, rows = y) of points; -1 outside `area`."""
    ny, nx = shape
    x = np.asarray(x, dtype=float)
    y = np.asarray(y, dtype=float)
    fx = (x - area[0]) / (area[2] - area[0])
    fy = (y - area[1]) / (area[3] - area[1])
    ix = np.clip(np.floor(fx * nx).astype(np.int64), 0, nx - 1)
    iy = np.clip(np.floor(fy * ny).astype(np.int64), 0, ny - 1)
    inside = (fx >= 0) & (fx <= 1) & (fy >= 0) & (fy <= 1)
    return np.where(inside, iy * nx + ix, -1)


@dataclass
class PlacementResult:
    obstacles: list[Obstacle]
    per_region: np.ndarray  # (regions, regions) placed count
    quota: np.ndarray  # (regions, regions) requested count


def _apportion(n: int, weights: np.ndarray, rng: np.random.Generator) -> np.ndarray:
    """Largest-remainder split of n over weights; ties broken at random."""
    w = np.asarray(weights, dtype=float).ravel()
    out = np.zeros(w.shape, dtype=np.int64)
    if n <= 0 or w.sum() <= 0:
        return out
    share = n * w / w.sum()
    out[:] = np.floor(share + 1e-9).astype(np.int64)
    rest = n - int(out.sum())
    if rest > 0:
        order = rng.permutation(len(w))
        frac = (share - out)[order]
        top = order[np.argsort(-frac, kind="stable")[:rest]]
        out[top] += 1
    return out


@njit(cache=True)
def _clears(dx, dy, m):
    """np.hypot(dx, dy) >= m, exactly, mostly without the (slow) hypot call."""
    d2 = dx * dx + dy * dy
    m2 = m * m
    if d2 > m2 * _SURELY_CLEAR:
        return True
    if d2 < m2 * _SURELY_CLOSE:
        return False
    return math.hypot(dx, dy) >= m


@njit(cache=True)
def _accept_batch(cell, off, t, geo, dims, flat_rho, keep_out, keep_room,
                  near_x, near_y, near_rho, n_near, room, taken):  # fmt: skip
    """Judge one batch of candidates in draw order; returns how many were taken.

    geo = (origin x, origin y, resolution, area x0, area y0, area width, area
    height); dims = (sampling grid columns, region columns, region rows, region
    or -1 for any). Candidate i sits at origin + (cell % nx + off) * res, in the
    region of `region_index`. It is taken iff it lies in the region, keeps
    keep_room[t] from every keep-out point and min(rho_i, rho_j) from every
    obstacle j in near_*[:n_near] (those in reach before the batch, then the ones
    taken from it). Taken candidates are appended to near_* and their batch
    indices written to `taken`; at most `room` are taken. Every float expression
    is the one numpy evaluates in `region_index` and in the spacing rule, so each
    decision is the plain sampler's.
    """
    nx, nrx, nry, region = dims[0], dims[1], dims[2], dims[3]
    count = 0
    n = n_near
    for i in range(len(cell)):
        c = cell[i]
        x = geo[0] + (float(c % nx) + off[i, 0]) * geo[2]
        y = geo[1] + (float(c // nx) + off[i, 1]) * geo[2]
        fx = (x - geo[3]) / geo[5]
        fy = (y - geo[4]) / geo[6]
        if not (fx >= 0.0 and fx <= 1.0 and fy >= 0.0 and fy <= 1.0):
            continue  # outside the region area: never taken
        ix = min(max(int(math.floor(fx * nrx)), 0), nrx - 1)
        iy = min(max(int(math.floor(fy * nry)), 0), nry - 1)
        reg = iy * nrx + ix
        if region >= 0 and reg != region:
            continue
        rho = flat_rho[reg]
        ok = True
        need = keep_room[t[i]]
        for j in range(keep_out.shape[0]):
            if not _clears(x - keep_out[j, 0], y - keep_out[j, 1], need):
                ok = False
                break
        if not ok:
            continue
        # Newest first: those lie in the region and reject the most candidates
        # (the verdict does not depend on the order).
        for j in range(n - 1, -1, -1):
            if not _clears(x - near_x[j], y - near_y[j], min(rho, near_rho[j])):
                ok = False
                break
        if not ok:
            continue
        near_x[n] = x
        near_y[n] = y
        near_rho[n] = rho
        n += 1
        taken[count] = i
        count += 1
        if count >= room:
            break
    return count


@dataclass(frozen=True)
class _Candidates:
    """Where each obstacle type may be drawn; read-only, shared by equal scenes."""

    grid: Grid  # sampling grid (its data only gives the shape)
    zone_cells: np.ndarray  # (ny, nx) bool: cell inside an obstacle zone
    cells: list  # per type: flat indices of allowed cells
    cell_region: list  # per type: region of each allowed cell centre
    region_of_cell: np.ndarray  # (ny * nx,) region of every cell centre, -1 outside
    weights: np.ndarray  # zone cells per region, shaped as the regions


_CANDIDATE_CACHE: dict = {}
_CANDIDATE_CACHE_SIZE = 8


def _candidates(types, bounds, walls, zones, area, region_shape) -> _Candidates:
    """The candidate cells of a scene, computed once per distinct scene: they depend
    on the obstacle types, bounds, known walls, zones and density regions only, which
    every episode of a maze layout (or of a fixed world) shares."""
    walls = np.asarray(walls, dtype=float).reshape(-1, 4)
    zones = np.asarray(zones, dtype=float)
    key = (
        tuple(types),
        np.asarray(bounds, dtype=float).tobytes(),
        walls.tobytes(),
        zones.shape,
        zones.tobytes(),
        np.asarray(area, dtype=float).tobytes(),
        tuple(region_shape),
    )
    hit = _CANDIDATE_CACHE.get(key)
    if hit is None:
        hit = _find_candidates(types, bounds, walls, zones, area, region_shape)
        if len(_CANDIDATE_CACHE) >= _CANDIDATE_CACHE_SIZE:
            _CANDIDATE_CACHE.pop(next(iter(_CANDIDATE_CACHE)))
        _CANDIDATE_CACHE[key] = hit
    return hit


def _find_candidates(types, bounds, walls, zones, area, region_shape) -> _Candidates:
    grid = raster.empty_grid(bounds, SAMPLING_RESOLUTION)
    zone_cells = raster.rects_mask(zones, grid, rule="inside")
    ny, nx = grid.data.shape
    # Regions are axis-aligned: index columns and rows separately.
    cx, _ = grid.cell_to_world(0, np.arange(nx))
    _, cy = grid.cell_to_world(np.arange(ny), 0)
    rx = region_index(cx, np.full(nx, area[1]), area, (1, region_shape[1]))
    ry = region_index(np.full(ny, area[0]), cy, area, (region_shape[0], 1))
    region_of_cell = np.where(
        (ry[:, None] >= 0) & (rx[None, :] >= 0),
        ry[:, None] * region_shape[1] + rx[None, :],
        -1,
    ).ravel()
    cells, cell_region = [], []
    for t in types:
        half = 0.5 * OBSTACLE_TYPES[t][1]
        grown = walls + np.array([-half, -half, half, half])
        blocked = raster.rects_mask(grown, grid, rule="overlap")
        allowed = np.flatnonzero((zone_cells & ~blocked).ravel())
        cells.append(allowed)
        cell_region.append(region_of_cell[allowed])
    counts = np.bincount(
        region_of_cell[zone_cells.ravel() & (region_of_cell >= 0)],
        minlength=int(np.prod(region_shape)),
    ).reshape(region_shape)
    for a in (grid.data, zone_cells, region_of_cell, counts, *cells, *cell_region):
        a.setflags(write=False)
    return _Candidates(grid, zone_cells, cells, cell_region, region_of_cell, counts)


class _Sampler:
    """Allowed candidate cells per obstacle type, and the spacing bookkeeping."""

    def __init__(self, spec, bounds, walls, zones, area, rho_regions, keep_out):
        self.spec = spec
        self.types = list(spec.types)
        self.area = area
        self.rho_regions = rho_regions
        self.keep_out = np.asarray(keep_out, dtype=float).reshape(-1, 2)
        found = _candidates(self.types, bounds, walls, zones, area, rho_regions.shape)
        self.grid = found.grid
        self.zone_cells = found.zone_cells
        self.cells = list(found.cells)  # per type: flat indices of allowed cells
        self.cell_region = list(found.cell_region)  # per type: region of each allowed cell
        self.region_of_cell = found.region_of_cell
        self._weights = found.weights
        cap = 64
        self.px = np.empty(cap)
        self.py = np.empty(cap)
        self.prho = np.empty(cap)
        self.ptype = np.empty(cap, dtype=np.int64)
        self.n = 0

    def region_weights(self) -> np.ndarray:
        """Zone cells per density region (the regions' share of the placements)."""
        return self._weights.copy()

    def _extend(self, x, y, rho, t) -> None:
        k = len(x)
        if self.n + k > len(self.px):
            grow = max(len(self.px), self.n + k - len(self.px))
            self.px = np.concatenate([self.px, np.empty(grow)])
            self.py = np.concatenate([self.py, np.empty(grow)])
            self.prho = np.concatenate([self.prho, np.empty(grow)])
            self.ptype = np.concatenate([self.ptype, np.empty(grow, dtype=np.int64)])
        sl = slice(self.n, self.n + k)
        self.px[sl], self.py[sl], self.prho[sl], self.ptype[sl] = x, y, rho, t
        self.n += k

    def fill(self, region: int, quota: int, rng: np.random.Generator) -> int:
        """Place up to `quota` obstacles in `region` (-1: anywhere); returns the count."""
        placed, tries = 0, 0
        budget = int(self.spec.max_tries)
        pools = []
        for k in range(len(self.types)):
            cells = self.cells[k] if region < 0 else self.cells[k][self.cell_region[k] == region]
            pools.append(cells)
        usable = [k for k, p in enumerate(pools) if len(p)]
        if not usable or quota <= 0:
            return 0
        res = self.grid.resolution
        nx = self.grid.data.shape[1]
        sizes = np.array([OBSTACLE_TYPES[t][1] for t in self.types])
        radii = np.array(
            [
                0.5 * s * (np.sqrt(2.0) if OBSTACLE_TYPES[t][0] == "box" else 1.0)
                for t, s in zip(self.types, sizes, strict=True)
            ]
        )
        flat_rho = np.ascontiguousarray(self.rho_regions, dtype=float).ravel()
        keep_room = float(self.spec.clearance) + radii
        # Only obstacles within reach of the region can reject its candidates.
        if region < 0:
            near = np.arange(self.n)
        else:
            ny_r, nx_r = self.rho_regions.shape
            ax0, ay0, ax1, ay1 = self.area
            wx, wy = (ax1 - ax0) / nx_r, (ay1 - ay0) / ny_r
            rx0 = ax0 + (region % nx_r) * wx
            ry0 = ay0 + (region // nx_r) * wy
            reach = float(flat_rho.max()) + res
            px, py = self.px[: self.n], self.py[: self.n]
            near = np.flatnonzero(
                (px > rx0 - reach) & (px < rx0 + wx + reach)
                & (py > ry0 - reach) & (py < ry0 + wy + reach)
            )  # fmt: skip
        # Room for every obstacle this call may add: the kernel appends in place.
        n_near = len(near)
        near_x = np.empty(n_near + quota)
        near_y = np.empty(n_near + quota)
        near_rho = np.empty(n_near + quota)
        near_x[:n_near] = self.px[near]
        near_y[:n_near] = self.py[near]
        near_rho[:n_near] = self.prho[near]
        # Spans exactly as `region_index` computes them (the area may hold numpy scalars).
        area = self.area
        nry, nrx = self.rho_regions.shape
        origin = self.grid.origin
        geo = np.array(
            [origin[0], origin[1], res, area[0], area[1], area[2] - area[0], area[3] - area[1]],
            dtype=float,
        )
        dims = np.array([nx, nrx, nry, region], dtype=np.int64)
        keep_out = np.ascontiguousarray(self.keep_out)
        taken = np.empty(_BATCH, dtype=np.int64)
        usable_arr = np.asarray(usable)
        while placed < quota and tries < budget:
            b = min(_BATCH, budget - tries)
            tries += b
            if len(usable) == 1:
                k = usable[0]
                t = np.full(b, k, dtype=np.int64)
                cell = pools[k][rng.integers(0, len(pools[k]), size=b)]
            else:
                t = usable_arr[rng.integers(0, len(usable), size=b)]
                cell = np.empty(b, dtype=np.int64)
                for k in usable:
                    sel = t == k
                    cell[sel] = pools[k][rng.integers(0, len(pools[k]), size=int(sel.sum()))]
            off = rng.random((b, 2))
            got = _accept_batch(cell, off, t, geo, dims, flat_rho, keep_out, keep_room,
                                near_x, near_y, near_rho, n_near, quota - placed,
                                taken)  # fmt: skip
            if got:
                new = slice(n_near, n_near + got)
                self._extend(near_x[new], near_y[new], near_rho[new], t[taken[:got]])
                n_near += got
                placed += got
        return placed

    def obstacles(self) -> list[Obstacle]:
        return [
            Obstacle(
                type=self.types[int(k)],
                x=float(x),
                y=float(y),
                size=float(OBSTACLE_TYPES[self.types[int(k)]][1]),
            )
            for x, y, k in zip(
                self.px[: self.n], self.py[: self.n], self.ptype[: self.n], strict=True
            )
        ]


def place_obstacles(
    spec: ObstacleSpec,
    requested: int,
    bounds,
    walls: np.ndarray,
    zones: np.ndarray,
    area,
    rho_regions: np.ndarray,
    keep_out,
    rng: np.random.Generator,
) -> PlacementResult:
    """Place up to `requested` obstacles; fewer when they do not fit in the budget."""
    sampler = _Sampler(spec, bounds, walls, zones, area, rho_regions, keep_out)
    shape = rho_regions.shape
    per_region = np.zeros(shape, dtype=np.int64)
    if spec.placement == "uniform":
        quota = _apportion(requested, sampler.region_weights(), rng).reshape(shape)
        if requested > 0:
            sampler.fill(-1, requested, rng)
            ox, oy = sampler.px[: sampler.n], sampler.py[: sampler.n]
            idx = region_index(ox, oy, area, shape)
            per_region = np.bincount(idx[idx >= 0], minlength=rho_regions.size).reshape(shape)
    else:
        # REFERENCE: round(n / 25) per region; a largest-remainder split by the
        # zone area of each region keeps the total at exactly n.
        quota = _apportion(requested, sampler.region_weights(), rng).reshape(shape)
        for r in range(rho_regions.size):
            per_region.flat[r] = sampler.fill(r, int(quota.flat[r]), rng)
    return PlacementResult(obstacles=sampler.obstacles(), per_region=per_region, quota=quota)
