"""The global costmap: what the global planner believes about the world.

It starts as the known map (walls only; random obstacles are unknown) and is
updated from depth scans: each return marks its cell lethal, and the cells a ray
crosses before its return (or up to `range_max` when it has none) are cleared,
known walls included, because the known map may show walls that are not there.

Cost convention (`Costmap.cost`, float32, (ny, nx)), after ROS costmap_2d, with d
the distance [m] between a cell's centre and the centre of the nearest lethal cell:

- `inf` where d <= robot_radius: lethal and inscribed cells, not traversable;
- exp(-cost_scaling * (d - robot_radius)) in (0, 1) where robot_radius < d <=
  inflation_radius, so paths keep off obstacles where there is room;
- 0 elsewhere.

The planner prices a move by its length times 1 + w * (mean cost of the two cells).
Inflation is incremental: only the kernel neighbourhood of changed cells is touched.
"""

from __future__ import annotations

import numpy as np

from navtuner_cli.nav import _numba_costmap as _k
from navtuner_cli.worlds.grid import Grid


def inflation_cost(d, robot_radius: float, inflation_radius: float, cost_scaling: float):
    """Cell cost (module convention) at distance `d` [m] from the nearest lethal cell."""
    d = np.asarray(d, dtype=np.float64)
    with np.errstate(over="ignore", invalid="ignore"):
        out = np.where(d <= inflation_radius, np.exp(-cost_scaling * (d - robot_radius)), 0.0)
    out = np.where(d <= robot_radius, np.inf, out)
    return out.astype(np.float32)


class Costmap:
    """Lethal / inscribed / inflated cost grid over the known map, updated from scans.

    `grid` shares the geometry of the known map; its `data` is the live lethal mask.
    After each `update`, `last_cleared` and `last_marked` hold the (K, 2) cells
    (iy, ix) that changed state and `last_bbox` their bounding box (iy0, iy1, ix0,
    ix1, exclusive ends) or None. `version` counts changes; `decreases` lists
    (version, bbox) of regions where costs went down, for planners that keep
    search state across changes.
    """

    def __init__(
        self,
        known: Grid,
        robot_radius: float,
        inflation_radius: float = 0.5,
        cost_scaling: float = 10.0,
        clear_tolerance: float | None = None,
        clear_margin: float | None = None,
    ):
        res = float(known.resolution)
        self.resolution = res
        self.robot_radius = float(robot_radius)  # [m]
        self.inflation_radius = float(inflation_radius)  # [m]
        self.cost_scaling = float(cost_scaling)  # [1/m]
        # A ray clears a cell only if it passes within this distance of the cell
        # centre, and stops this far short of its return.
        self.clear_tolerance = 0.5 * res if clear_tolerance is None else float(clear_tolerance)
        self.clear_margin = res if clear_margin is None else float(clear_margin)
        self.lethal = np.ascontiguousarray(np.asarray(known.data, dtype=bool)).copy()
        self.grid = Grid(data=self.lethal, origin=tuple(map(float, known.origin)), resolution=res)
        ny, nx = self.lethal.shape
        self._radius = max(self.inflation_radius, self.robot_radius)  # kernel radius [m]
        self._build_kernel()
        self.dist = np.full((ny, nx), np.inf, dtype=np.float32)
        self.cost = np.zeros((ny, nx), dtype=np.float32)
        self._recompute_all()
        self._scan_stamp = np.zeros(ny * nx, dtype=np.int64)
        self._dirty = np.zeros(ny * nx, dtype=np.int64)
        self._scan_id = 0
        # Scratch buffers of `scan_changes`, grown to the largest scan seen.
        self._hits = np.empty(0, dtype=np.int64)
        self._cleared = np.empty(0, dtype=np.int64)
        self._ray_cos = np.empty(0)
        self._ray_sin = np.empty(0)
        self.version = 0
        self.decreases: list[tuple[int, tuple[int, int, int, int]]] = []
        self.last_cleared = np.empty((0, 2), dtype=np.int64)
        self.last_marked = np.empty((0, 2), dtype=np.int64)
        self.last_bbox: tuple[int, int, int, int] | None = None

    def _build_kernel(self):
        res = self.resolution
        n = int(np.floor(self._radius / res)) + 1
        dy, dx = np.mgrid[-n : n + 1, -n : n + 1]
        d = np.sqrt((dy * dy + dx * dx).astype(np.float64)) * res
        keep = d <= self._radius
        order = np.argsort(d[keep], kind="stable")
        self._kdy = dy[keep][order].astype(np.int64)
        self._kdx = dx[keep][order].astype(np.int64)
        kd = d[keep][order]
        self._kd = kd.astype(np.float32)
        self._kc = inflation_cost(kd, self.robot_radius, self.inflation_radius, self.cost_scaling)
        # Flat index steps of the offsets, the first entry at each entry's distance
        # and the half-width in cells, for `apply_changes`.
        nx = self.lethal.shape[1]
        self._kflat = self._kdy * nx + self._kdx
        self._kfirst = np.searchsorted(self._kd, self._kd, side="left").astype(np.int64)
        self._kr = int(np.abs(self._kdy).max())

    def _recompute_all(self):
        """Distance and cost of every cell from scratch: the kernel stamped from every
        lethal cell on an obstacle's boundary: the exact Euclidean transform cut at the
        kernel radius, float for float (tests/nav/test_exact_kernels.py)."""
        ny, nx = self.lethal.shape
        self.dist.fill(np.inf)
        self.cost.fill(0.0)
        _k.inflate_all(
            self.lethal.reshape(-1), self.dist.reshape(-1), self.cost.reshape(-1), nx, ny,
            self._kdy, self._kdx, self._kd, self._kc,
        )  # fmt: skip

    # ------------------------------------------------------------------ updates
    def update(self, pose, ranges, angles, range_max, range_min: float = 0.0) -> bool:
        """Mark and clear cells from one depth scan taken at `pose` (x, y, yaw).

        `angles` [rad] are in the robot frame; a range above `range_max` means no
        return (clear up to range_max), NaN or below `range_min` means no information.
        Returns True if any cell became lethal or free."""
        self._scan_id += 1
        ny, nx = self.lethal.shape
        ranges = np.ascontiguousarray(ranges, dtype=np.float64)
        angles = np.ascontiguousarray(angles, dtype=np.float64)
        range_max = float(range_max)
        n = ranges.shape[0]
        if self._hits.shape[0] < n:
            self._hits = np.empty(n, dtype=np.int64)
            self._ray_cos = np.empty(n)
            self._ray_sin = np.empty(n)
        need = _k.clear_capacity(n, range_max, self.resolution)
        if self._cleared.shape[0] < need:
            self._cleared = np.empty(need, dtype=np.int64)
        origin = self.grid.origin
        lc, lm, bbox, dec, changed = _k.update_from_scan(
            self.lethal.reshape(-1), self.dist.reshape(-1), self.cost.reshape(-1),
            self._scan_stamp, self._dirty, self._scan_id, nx, ny, origin[0], origin[1],
            self.resolution,
            float(pose[0]), float(pose[1]), float(pose[2]), ranges, angles, float(range_min),
            range_max, self.clear_margin, self.clear_tolerance, self._kdy, self._kdx, self._kd,
            self._kc, self._kflat, self._kfirst, self._kr, self._hits, self._cleared,
            self._ray_cos, self._ray_sin,
        )  # fmt: skip
        self.last_cleared, self.last_marked = lc, lm
        if not changed:
            self.last_bbox = None
            return False
        self._scan_id += 1
        self._logged(dec, bbox)
        return True

    def set_cells(self, cells, lethal: bool) -> bool:
        """Force cells (K, 2) (iy, ix) lethal or free (e.g. a bumper hit). Returns changed."""
        cells = np.asarray(cells, dtype=np.int64).reshape(-1, 2)
        ny, nx = self.lethal.shape
        ok = (cells[:, 0] >= 0) & (cells[:, 0] < ny) & (cells[:, 1] >= 0) & (cells[:, 1] < nx)
        flat = np.unique(cells[ok, 0] * nx + cells[ok, 1])
        state = self.lethal.reshape(-1)[flat]
        change = flat[state != lethal]
        empty = np.empty(0, dtype=np.int64)
        return self._apply(empty, change) if lethal else self._apply(change, empty)

    def _apply(self, cleared: np.ndarray, marked: np.ndarray) -> bool:
        ny, nx = self.lethal.shape
        self.last_cleared, self.last_marked, bbox = _k.changed_cells(cleared, marked, nx)
        if cleared.size == 0 and marked.size == 0:
            self.last_bbox = None
            return False
        self._scan_id += 1
        dec = _k.apply_changes(
            self.lethal.reshape(-1), self.dist.reshape(-1), self.cost.reshape(-1), nx, ny,
            cleared, marked,
            self._kdy, self._kdx, self._kd, self._kc, self._kflat, self._kfirst, self._kr,
            self._dirty, self._scan_id,
        )  # fmt: skip
        self._logged(dec, bbox)
        return True

    def _logged(self, dec, bbox) -> None:
        """Count a change; log its decrease box `dec` (y0 = -1: none) and cell box."""
        self.version += 1
        y0, y1, x0, x1 = dec
        if y0 >= 0:
            self.decreases.append((self.version, (int(y0), int(y1), int(x0), int(x1))))
        self.last_bbox = bbox

    # ------------------------------------------------------------------ queries
    @property
    def blocked(self) -> np.ndarray:
        """(ny, nx) bool: lethal or inscribed cells (not traversable)."""
        return ~(self.cost < np.inf)

    def _cells(self, xy):
        xy = np.asarray(xy, dtype=np.float64).reshape(-1, 2)
        iy, ix = self.grid.world_to_cell(xy[:, 0], xy[:, 1])
        return iy, ix, self.grid.inside(iy, ix)

    def is_blocked(self, path_xy: np.ndarray, start_index: int = 0) -> bool:
        """True if any path point from `start_index` on lies on a lethal or inscribed
        cell or off the map. `start_index` lets a caller skip the robot's own cells."""
        iy, ix, inside = self._cells(np.asarray(path_xy).reshape(-1, 2)[start_index:])
        if not inside.all():
            return True
        return bool((~(self.cost[iy, ix] < np.inf)).any())

    def cost_at(self, xy) -> np.ndarray:
        """Cell cost at world points (inf off the map)."""
        iy, ix, inside = self._cells(xy)
        out = np.full(iy.shape, np.inf, dtype=np.float32)
        out[inside] = self.cost[iy[inside], ix[inside]]
        return out

    def distance_to_obstacle(self, xy) -> np.ndarray:
        """Distance [m] from the cells of world points to the nearest lethal cell centre.

        Exact up to max(inflation_radius, robot_radius), inf beyond; 0 off the map."""
        iy, ix, inside = self._cells(xy)
        out = np.zeros(iy.shape, dtype=np.float64)
        out[inside] = self.dist[iy[inside], ix[inside]]
        return out
