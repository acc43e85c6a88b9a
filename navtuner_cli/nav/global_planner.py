"""The global planner: NavFn-equivalent optimal paths on the inflated costmap.

Paths are optimal on the 8-connected cell graph of `navtuner_cli.nav._numba_search`:
a move costs its length times 1 + cost_weight * (mean cell cost of its two cells),
lethal and inscribed cells are impassable and diagonal moves never cut a corner of
one. The default weight 4 is NavFn's: cost 50 + 0.8 * c for ROS costs c <= 252 is
50 * (1 + 4.03 * c / 252).

Speed comes from Generalized Adaptive A* with the goal fixed for an episode: the
first plan runs one Dijkstra from the goal over the whole map; that cost-to-go
field is the A* heuristic of every later plan. It stays admissible and consistent
while costs only rise (obstacles being sensed); after each search the expanded
cells' values are raised to cost* - g (tighter, still consistent); where costs fell
(cells cleared) the field is repaired by propagating the decrease. A replan whose
path is unaffected therefore expands little more than the path's cells.

Start in a non-traversable cell (the robot brushing an obstacle makes its own cell
inscribed): the plan first leaves through inscribed (never lethal) cells, priced
at the highest inflation cost, by the cheapest way within `escape_radius`; no such
way means no plan. A goal cell that is not traversable means no plan.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from navtuner_cli.nav import _numba_search as _s
from navtuner_cli.nav.costmap import Costmap

DEFAULT_COST_WEIGHT = 4.0


@dataclass
class Plan:
    path: np.ndarray  # (N, 2) world xy [m]: robot position, cell centres, goal position
    cost: float  # path cost on the cell graph (metres weighted by cell costs)
    length: float  # polyline length of `path` [m]
    cells: np.ndarray = field(default_factory=lambda: np.empty((0, 2), dtype=np.int64))
    expanded: int = 0  # cells expanded by the search (diagnostics)


class _Buffers:
    """Per-cell search state reused across searches (never cleared; see `astar`).

    Only `stamp` (0: never opened) and `pos` (-1: not on the heap) need initial
    values: `g` and `parent` are read only where the stamp says this search wrote
    them, the rest are scratch."""

    def __init__(self, n: int):
        self.g = np.empty(n, dtype=np.float64)
        self.parent = np.empty(n, dtype=np.int64)
        self.stamp = np.zeros(n, dtype=np.int64)
        self.epoch = 0
        self.hk = np.empty(n, dtype=np.float64)
        self.hn = np.empty(n, dtype=np.int64)
        self.pos = np.full(n, -1, dtype=np.int64)
        self.closed = np.empty(n, dtype=np.int64)

    def next_epoch(self) -> int:
        self.epoch += 1
        return self.epoch


def _search(cost_flat, nx, ny, w, res, goal, seeds, seed_g, heur, use_field, buf):
    epoch = buf.next_epoch()
    total, expanded = _s.astar(
        cost_flat,
        nx,
        ny,
        w,
        res,
        goal,
        seeds,
        seed_g,
        heur,
        use_field,
        buf.g,
        buf.parent,
        buf.stamp,
        epoch,
        buf.hk,
        buf.hn,
        buf.pos,
        buf.closed,
    )
    if not np.isfinite(total):
        return None, expanded
    return (_s.extract_path(buf.parent, goal, nx), float(total)), expanded


def grid_shortest_path(
    cost_grid,
    start_cell,
    goal_cell,
    resolution: float = 1.0,
    cost_weight: float = DEFAULT_COST_WEIGHT,
):
    """Optimal 8-connected path on a cell-cost grid (module's move model, A* octile).

    `cost_grid` (ny, nx): cell costs >= 0, inf = impassable (the `Costmap.cost`
    convention); cells are (iy, ix). Returns (cells (N, 2) int64 from start to goal,
    cost) or None if the goal is unreachable or either end is impassable."""
    c = np.ascontiguousarray(cost_grid, dtype=np.float32)
    ny, nx = c.shape
    sy, sx = (int(v) for v in start_cell)
    gy, gx = (int(v) for v in goal_cell)
    for iy, ix in ((sy, sx), (gy, gx)):
        if not (0 <= iy < ny and 0 <= ix < nx) or not np.isfinite(c[iy, ix]):
            return None
    buf = _Buffers(ny * nx)
    seeds = np.array([sy * nx + sx], dtype=np.int64)
    found, _ = _search(
        c.reshape(-1),
        nx,
        ny,
        float(cost_weight),
        float(resolution),
        gy * nx + gx,
        seeds,
        np.zeros(1),
        np.empty(1),
        False,
        buf,
    )
    return found


class GlobalPlanner:
    """Replans optimal paths from the robot to a fixed goal on a live `Costmap`."""

    def __init__(
        self,
        costmap: Costmap,
        goal_xy,
        cost_weight: float = DEFAULT_COST_WEIGHT,
        escape_radius: float | None = None,
    ):
        self.costmap = costmap
        self.cost_weight = float(cost_weight)
        # Far enough to leave the inscribed ring of an obstacle the robot touches.
        r = 2.0 * costmap.robot_radius if escape_radius is None else float(escape_radius)
        self.escape_cells = max(1, int(np.ceil(r / costmap.resolution)))
        ny, nx = costmap.cost.shape
        self._buf = _Buffers(ny * nx)
        self._field = np.full(ny * nx, np.inf)
        self._field_version = -1  # costmap version the field is consistent with
        self._decrease_index = 0  # entries of costmap.decreases already repaired
        self.field_builds = 0  # full Dijkstra runs (diagnostics)
        self.field_repairs = 0  # decrease repairs (diagnostics)
        self.last_expanded = 0
        self.goal_xy = (float(goal_xy[0]), float(goal_xy[1]))
        gy, gx = costmap.grid.world_to_cell(self.goal_xy[0], self.goal_xy[1])
        self.goal_cell = (int(gy), int(gx))
        inside = 0 <= self.goal_cell[0] < ny and 0 <= self.goal_cell[1] < nx
        self._goal = self.goal_cell[0] * nx + self.goal_cell[1] if inside else -1
        self._no_boxes = np.empty((0, 4), dtype=np.int64)

    def _new_boxes(self) -> np.ndarray:
        """Decrease boxes since the field's version, grown by the 1-cell ring, (K, 4)."""
        fresh = self.costmap.decreases[self._decrease_index :]
        fv = self._field_version
        rows = [b for version, b in fresh if version > fv]
        if not rows:
            return self._no_boxes
        return np.array(rows, dtype=np.int64) + np.array([-1, 1, -1, 1], dtype=np.int64)

    def cost_to_go(self, xy) -> np.ndarray:
        """Lower bound of the cost [weighted m] from world points to the goal, from the
        search field (NavFn's navigation function); inf off the map or where no plan
        has reached yet. Consistent with the latest `plan` call."""
        xy = np.asarray(xy, dtype=float).reshape(-1, 2)
        if self._field_version < 0:
            return np.full(len(xy), np.inf)
        return _s.field_at(xy, *self.field_lookup())

    def field_lookup(self):
        """The navigation function as `LocalPlanner.plan` reads it: (values (ny * nx,),
        origin x, origin y, resolution, nx, ny); values are inf where no plan has
        reached yet (everywhere before the first plan), as `cost_to_go` gives them."""
        cm = self.costmap
        ny, nx = cm.cost.shape
        origin = cm.grid.origin
        return self._field, float(origin[0]), float(origin[1]), float(cm.grid.resolution), nx, ny

    def plan(self, start_xy) -> Plan | None:
        """Optimal path from `start_xy` to the goal on the current costmap, or None."""
        cm = self.costmap
        ny, nx = cm.cost.shape
        origin = cm.grid.origin
        buf = self._buf
        version = cm.version
        boxes = self._new_boxes() if version != self._field_version else self._no_boxes
        outcome, total, expanded, built, path, cells, length = _s.plan_to_goal(
            cm.cost.reshape(-1), cm.lethal.reshape(-1), nx, ny, self.cost_weight,
            cm.resolution, float(origin[0]), float(origin[1]), float(cm.grid.resolution),
            float(start_xy[0]), float(start_xy[1]), self.goal_xy[0], self.goal_xy[1],
            self._goal, self._field, self._field_version, version, boxes,
            self.escape_cells, buf.g, buf.parent, buf.stamp, buf.epoch, buf.hk, buf.hn,
            buf.pos, buf.closed,
        )  # fmt: skip
        if outcome == _s.PLAN_OFF_MAP:
            return None
        self.last_expanded = expanded
        if outcome == _s.PLAN_GOAL_BLOCKED:
            return None
        if built:
            self.field_builds += 1
        elif version != self._field_version:
            self.field_repairs += len(boxes)
        self._field_version = version
        self._decrease_index = len(cm.decreases)
        if outcome == _s.PLAN_NO_ESCAPE:
            return None
        buf.epoch += 1
        if outcome != _s.PLAN_FOUND:
            return None
        return Plan(path=path, cost=total, length=length, cells=cells, expanded=expanded)
