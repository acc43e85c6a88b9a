"""The navigator: glues costmap, global planner, egocircle and local planner.

It holds the current `Params` (the 7 tunable parameters) and accepts new ones
while running: `set_params` is the dynamic-reconfiguration hook the tuners use.
One `step` is one local planning cycle (5 Hz): update the maps from the scan,
replan globally when due (every 1/f_GP s) or on an event, then ask the local
planner for (v, w). The events: the local planner found nothing feasible (the
paper's dead end), and, only if `planner.blocked_replan_range` is not 0, a newly
sensed obstacle blocking the current path within that range. The paper counts
a path that sensing shows blocked among the needs that the periodic replan
meets, not among the special events, so that event is off by default.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field

import numpy as np
from numba import njit

from navtuner_cli.nav.costmap import Costmap
from navtuner_cli.nav.egocircle import EgoCircle
from navtuner_cli.nav.global_planner import GlobalPlanner, Plan
from navtuner_cli.nav.local_planner import LocalPlanner, LocalResult
from navtuner_cli.params import Params
from navtuner_cli.spec import PlannerSpec, RobotSpec
from navtuner_cli.worlds.grid import Grid

COMPONENTS = ("costmap", "egocircle", "global_planner", "local_planner")


@dataclass
class NavStep:
    v: float  # [m/s]
    w: float  # [rad/s]
    local: LocalResult
    replanned: bool
    replan_reason: str  # "", "period", "infeasible", "blocked", "no_path"


@dataclass
class NavTimers:
    """Accumulated wall time per component [s] and replan durations [s]."""

    total: dict = field(default_factory=lambda: dict.fromkeys(COMPONENTS, 0.0))
    replans: list = field(default_factory=list)


class Navigator:
    def __init__(
        self,
        known: Grid,
        goal,
        planner: PlannerSpec,
        robot: RobotSpec,
        params: Params,
        range_max: float,
    ):
        self.goal = np.asarray(goal, dtype=float)[:2]
        self.planner_spec = planner
        self.robot = robot
        self.range_max = float(range_max)
        self.costmap = Costmap(
            known,
            robot.radius,
            inflation_radius=planner.costmap_inflation_radius,
            cost_scaling=planner.costmap_cost_scaling,
        )
        self.global_planner = GlobalPlanner(self.costmap, self.goal)
        self.egocircle = EgoCircle(planner.egocircle_bins, max_range=self.range_max)
        self.local_planner = LocalPlanner(planner, robot, params)
        self.params = params
        self.plan: Plan | None = None
        self.replans = 0
        self.timers = NavTimers()
        self._last_plan_t = -np.inf
        self._force_replan = True
        self._infeasible_since: float | None = None
        self.recovery = ""  # "", "stop", "escape", "rotate": what the robot does instead

    def set_params(self, params: Params) -> None:
        """Apply new parameters; they take effect at the next cycle."""
        self.params = params
        self.local_planner.set_params(params)

    @property
    def path(self) -> np.ndarray | None:
        return None if self.plan is None else self.plan.path

    def update_maps(self, pose: np.ndarray, ranges, angles) -> bool:
        """The cycle's map work, before either planner runs: the costmap and the
        egocircle from the scan, then the egocircle's static layer from the
        costmap's lethal cells (when `static_in_egocircle`). True if the costmap
        changed."""
        tm = self.timers.total
        c0 = time.perf_counter()
        changed = self.costmap.update(pose, ranges, angles, self.range_max)
        c1 = time.perf_counter()
        self.egocircle.update(pose, ranges, angles, self.range_max)
        if self.planner_spec.static_in_egocircle:
            cm = self.costmap
            self.egocircle.set_static_from_lethal(
                cm.lethal, cm.grid.origin[0], cm.grid.origin[1], cm.resolution,
                float(pose[0]), float(pose[1]), float(pose[2]), float(self.params.max_depth),
            )  # fmt: skip
        tm["costmap"] += c1 - c0
        tm["egocircle"] += time.perf_counter() - c1
        return changed

    def step(self, t: float, pose, velocity, ranges, angles) -> NavStep:
        pose = np.asarray(pose, dtype=float)
        self._pose = pose
        tm = self.timers.total
        changed = self.update_maps(pose, ranges, angles)

        reason = self._replan_reason(t, changed)
        if reason:
            g0 = time.perf_counter()
            self.plan = self.global_planner.plan(pose[:2])
            dt = time.perf_counter() - g0
            tm["global_planner"] += dt
            self.timers.replans.append(dt)
            self.replans += 1
            self._last_plan_t = t
            self._force_replan = False
            if self.plan is None:
                reason = "no_path"

        l0 = time.perf_counter()
        local = self.local_planner.plan(
            t, pose, velocity, self.egocircle, self.path, self.goal,
            field=self.global_planner.field_lookup() if self.plan is not None else None,
        )  # fmt: skip
        tm["local_planner"] += time.perf_counter() - l0
        v, w = local.v, local.w
        if not local.feasible:
            # A special event for the global planner: replan at the next cycle.
            self._force_replan = True
            v, w, self.recovery = self._recover(t, local)
        else:
            self._infeasible_since = None
            self.recovery = ""
        return NavStep(v, w, local, bool(reason), reason)

    def _replan_reason(self, t: float, map_changed: bool) -> str:
        if self._force_replan or self.plan is None:
            return "infeasible" if self.plan is not None else "period"
        if t - self._last_plan_t >= 1.0 / self.params.planner_frequency - 1e-9:
            return "period"
        if map_changed:
            reach = self._blocked_range()
            if reach > 0 and self._ahead_blocked(reach):
                return "blocked"
        return ""

    def _ahead_blocked(self, reach: float) -> bool:
        """`costmap.is_blocked(self._path_ahead())` in one pass over the path."""
        cm = self.costmap
        path = self.plan.path
        if len(path) == 0:
            return cm.is_blocked(self._path_ahead())
        return _path_ahead_blocked(
            path, float(self._pose[0]), float(self._pose[1]), reach, 2.0 * self.robot.radius,
            cm.cost, float(cm.grid.origin[0]), float(cm.grid.origin[1]), float(cm.resolution),
        )  # fmt: skip

    def _blocked_range(self) -> float:
        """How far along the path a new obstacle forces an immediate replan [m]:
        `planner.blocked_replan_range`, or d_LA when that is negative."""
        r = float(self.planner_spec.blocked_replan_range)
        return float(self.params.max_depth) if r < 0 else r

    def _path_ahead(self) -> np.ndarray:
        """The part of the current path the local planner looks at: from the point
        nearest the robot until it first leaves the look-ahead d_LA, minus the robot's
        own footprint (the robot may stand in an inflated cell it is leaving). A
        blockage further away waits for the periodic replan, so f_GP decides how soon
        the global path reflects what the robot has sensed."""
        path = self.plan.path
        d = np.hypot(*(path - self._pose[:2]).T)
        i = int(np.argmin(d))
        d = d[i:]
        beyond = np.flatnonzero(d > self._blocked_range())
        end = int(beyond[0]) if beyond.size else len(d)
        return path[i : i + end][d[:end] > 2.0 * self.robot.radius]

    def _recover(self, t: float, local: LocalResult) -> tuple[float, float, str]:
        """Commands while the local planner finds nothing feasible (move_base-style
        recovery): back away when the footprint itself is too close to an obstacle
        point; after `recovery_after` s without a feasible candidate, rotate in place so
        the 60 deg sensor looks around and the egocircle and costmap refresh."""
        if self._infeasible_since is None:
            self._infeasible_since = t
        near = self.robot.radius + self.planner_spec.footprint_padding
        pts = self.egocircle.points(near + 0.1)
        if len(pts):
            r = np.hypot(pts[:, 0], pts[:, 1])
            if r.min() < near:
                # Leave along the direction away from the close points (weighted by
                # nearness): drive if it lies ahead or behind, else turn in place
                # (always safe for a round footprint) to bring an axis onto it.
                u = -(pts / np.maximum(r, 1e-6)[:, None] ** 2).sum(axis=0)
                a = float(np.arctan2(u[1], u[0]))
                if abs(a) <= 0.25 * np.pi:
                    return self.planner_spec.recovery_speed, 0.0, "escape"
                if abs(a) >= 0.75 * np.pi:
                    return float(self.robot.min_v), 0.0, "escape"
                toward = a if abs(a) <= 0.5 * np.pi else a - np.sign(a) * np.pi
                return 0.0, float(np.sign(toward) * self.planner_spec.recovery_turn_rate), "escape"
        if t - self._infeasible_since >= self.planner_spec.recovery_after:
            return 0.0, self.planner_spec.recovery_turn_rate, "rotate"
        return 0.0, 0.0, "stop"


@njit(cache=True)
def _path_ahead_blocked(path, px, py, reach, skip, cost, x0, y0, res):
    """True if a point of `Navigator._path_ahead` (the path from the point nearest
    (px, py) until it first leaves `reach`, less points within `skip`) lies on a
    non-traversable cell or off the map; the floats of `Costmap.is_blocked`."""
    m = path.shape[0]
    d = np.empty(m)
    i_r = 0
    for i in range(m):
        d[i] = np.hypot(path[i, 0] - px, path[i, 1] - py)
        if d[i] < d[i_r]:
            i_r = i
    ny, nx = cost.shape
    for i in range(i_r, m):
        if d[i] > reach:
            break
        if not d[i] > skip:
            continue
        ix = np.int64(np.floor((path[i, 0] - x0) / res))
        iy = np.int64(np.floor((path[i, 1] - y0) / res))
        if iy < 0 or iy >= ny or ix < 0 or ix >= nx:
            return True
        if not cost[iy, ix] < np.inf:
            return True
    return False
