"""The egoTEB-style local planner: candidates per gap, TEB-like optimisation, selection
(REFERENCE sections 1 and 2). Runs at `PlannerSpec.local_rate` (5 Hz).

Each `plan()` cycle:

1. Gaps are found on the egocircle clipped at d_LA (`max_depth`), inflated by the
   robot radius (`gaps.find_gaps`). Each gap seeds one candidate band, a straight
   line from the robot to the gap's local goal (collision-free by construction
   of the inflated ranges). One more candidate, the global-plan class, follows
   the global path (world frame, transformed into the robot frame, from the
   robot's projection on it to where it leaves the egocircle; the straight line
   to the goal when there is no path). Bands never extend past d_LA.
2. Every band is a chain of poses about `band_spacing` apart (TEB's dt_ref of
   0.3 s at max_v, so that N poses look about N * 0.15 m ahead, as TEB's
   auto-resized bands do), at most `max_band_poses`. The interior poses are
   optimised by Gauss-Newton (`_teb.optimise`, all candidates in one numba call)
   on the TEB costs: time, obstacle distance below `min_obstacle_dist`
   (hard-ish), below `inflation_dist` (soft, only matters when larger than
   min_obstacle_dist) and the non-holonomic start. Obstacle distances are from
   each pose to the nearest egocircle point inside d_LA (a grid hash built once
   per cycle). Time steps and headings follow from the time-optimal profile
   under the velocity, turn-rate and acceleration limits (`_teb.evaluate`).
   Bands are re-seeded every cycle from their class's gap goal / the global path.
3. Cost of a candidate = total time + `selection_obst_cost_scale` x (obstacle +
   inflation costs) + cost-to-go / max_v, where the cost-to-go from the band's
   end is the global planner's navigation function there (cost to the goal
   around the obstacles on the costmap, so a band ending in a dead end pays for
   it); without one, or where the end lies on an inscribed cell, the distance to
   its nearest point on the global path ahead of the robot plus the path length
   remaining from there (plus `unreachable_end_penalty` in the second case).
4. Selection, as TEB's homotopy-class planner does it: the followed candidate's
   cost is multiplied by `selection_cost_hysteresis`; the global-plan class's by
   `selection_prefer_initial_plan`; the lowest cost wins, but a switch to another
   class is refused (the followed class is kept) while less than
   `switching_blocking_period` has passed since the last switch (the first
   choice after a reset counts as a switch). Classes are tracked across cycles:
   the global-plan class has id 0, a gap inherits the id of the previous cycle's
   gap whose goal (moved by the odometry) falls within its bins (+-
   `class_match_margin` bins), nearest goal angle first.
5. The winner's poses 0..`feasibility_check_no_poses` are checked against the
   egocircle footprint (robot radius vs egocircle points; intermediate points
   where poses are further apart than the radius). On failure the command is
   zero, the planner resets and `feasible=False` asks the navigator for a global
   replan.
6. The command (v, w) follows the first band segment (TEB style): the arc from
   the robot, tangent to its heading, through pose 1, run in that segment's time
   step, scaled to the v/w limits and to the acceleration reachable in one cycle.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from navtuner_cli.nav import _teb
from navtuner_cli.nav.egocircle import EgoCircle
from navtuner_cli.nav.gaps import Gap, find_gaps
from navtuner_cli.params import Params
from navtuner_cli.spec import PlannerSpec, RobotSpec

GLOBAL_CLASS = 0


@dataclass
class LocalResult:
    v: float  # [m/s]
    w: float  # [rad/s]
    feasible: bool
    candidates: list[np.ndarray]  # each (P, 3) poses, world frame; index 0: global-plan class
    costs: np.ndarray  # (C,) selection costs after hysteresis / prefer-initial factors
    selected: int  # index into candidates, -1 if none
    gaps: list[Gap]
    switched: bool
    reason: str
    classes: list[int] = field(default_factory=list)  # class id per candidate
    raw_costs: np.ndarray = field(default_factory=lambda: np.zeros(0))  # before the factors
    clearance: np.ndarray = field(default_factory=lambda: np.zeros(0))  # (C,) min pose clearance


def _to_robot(pose: np.ndarray, xy: np.ndarray) -> np.ndarray:
    c, s = np.cos(pose[2]), np.sin(pose[2])
    d = np.asarray(xy, dtype=float) - pose[:2]
    return np.stack([c * d[..., 0] + s * d[..., 1], -s * d[..., 0] + c * d[..., 1]], axis=-1)


def _to_world(pose: np.ndarray, xy: np.ndarray) -> np.ndarray:
    c, s = np.cos(pose[2]), np.sin(pose[2])
    return np.stack(
        [pose[0] + c * xy[..., 0] - s * xy[..., 1], pose[1] + s * xy[..., 0] + c * xy[..., 1]],
        axis=-1,
    )


def _resample(poly: np.ndarray, spacing: float, max_poses: int) -> np.ndarray:
    """Poses evenly spaced along a polyline (first and last kept)."""
    seg = np.hypot(*np.diff(poly, axis=0).T)
    cum = np.concatenate([[0.0], np.cumsum(seg)])
    length = cum[-1]
    count = int(min(max(int(np.ceil(length / spacing - 1e-9)) + 1, 2), max_poses))
    s = np.linspace(0.0, length, count)
    return np.stack([np.interp(s, cum, poly[:, 0]), np.interp(s, cum, poly[:, 1])], axis=1)


def _cut_at_radius(path_r: np.ndarray, radius: float) -> np.ndarray:
    """The prefix of a robot-frame polyline inside the circle, ended on the circle."""
    r = np.hypot(path_r[:, 0], path_r[:, 1])
    out = np.flatnonzero(r >= radius)
    if out.size == 0:
        return path_r
    k = int(out[0])
    if k == 0:
        return path_r[:1] * (radius / max(r[0], 1e-9))
    a, b = path_r[k - 1], path_r[k]
    # the point where the segment a-b crosses the circle
    d = b - a
    qa, qb, qc = d @ d, 2 * a @ d, a @ a - radius * radius
    t = (-qb + np.sqrt(max(qb * qb - 4 * qa * qc, 0.0))) / (2 * qa) if qa > 0 else 0.0
    return np.vstack([path_r[:k], a + min(max(t, 0.0), 1.0) * d])


class LocalPlanner:
    """egoTEB-style gap-based local planner (see the module docstring)."""

    def __init__(self, planner: PlannerSpec, robot: RobotSpec, params: Params):
        self.spec = planner
        self.robot = robot
        self._params = params
        self._next_id = 1
        self.reset()

    def set_params(self, params: Params) -> None:
        self._params = params

    @property
    def params(self) -> Params:
        return self._params

    def reset(self) -> None:
        self._classes: list[tuple[int, np.ndarray]] = []  # (id, goal in world frame)
        self._current: int | None = None
        self._last_switch = -np.inf
        self._turn_dir = 0

    # -- candidate classes ------------------------------------------------------------
    def _match_classes(self, pose: np.ndarray, gaps: list[Gap]) -> list[int]:
        n_bins = gaps[0].n_bins if gaps else 512
        width = 2 * np.pi / n_bins
        margin = int(self.spec.class_match_margin)
        pairs = []
        for cid, goal_w in self._classes:
            g = _to_robot(pose, goal_w)
            ang = np.arctan2(g[1], g[0])
            b = min(int((ang + np.pi) / width), n_bins - 1)
            for k, gap in enumerate(gaps):
                if gap.contains(b, margin):
                    ga = np.arctan2(gap.goal[1], gap.goal[0])
                    pairs.append((abs(np.arctan2(np.sin(ga - ang), np.cos(ga - ang))), k, cid))
        pairs.sort()
        ids = [-1] * len(gaps)
        used = set()
        for _, k, cid in pairs:
            if ids[k] < 0 and cid not in used:
                ids[k] = cid
                used.add(cid)
        for k in range(len(gaps)):
            if ids[k] < 0:
                ids[k] = self._next_id
                self._next_id += 1
        self._classes = [(ids[k], _to_world(pose, gaps[k].goal)) for k in range(len(gaps))]
        return ids

    # -- global-plan candidate --------------------------------------------------------
    def _global_seed(self, pose, global_path, goal, radius):
        if global_path is None or len(global_path) < 2:
            poly = np.vstack([[0.0, 0.0], _to_robot(pose, np.asarray(goal, float)[:2])])
            return _cut_at_radius(poly, radius), None
        path = np.asarray(global_path, dtype=float)[:, :2]
        i_r = int(np.argmin(np.hypot(*(path - pose[:2]).T)))
        ahead = _to_robot(pose, path[i_r:])
        poly = _cut_at_radius(np.vstack([[0.0, 0.0], ahead]), radius)
        return poly, i_r

    def _cost_to_go(self, ends_w, global_path, i_r, goal):
        if i_r is None:
            return np.hypot(*(ends_w - np.asarray(goal, float)[:2]).T)
        path = np.asarray(global_path, dtype=float)[:, :2]
        seg = np.hypot(*np.diff(path, axis=0).T)
        remaining = np.concatenate([np.cumsum(seg[::-1])[::-1], [0.0]])
        lo = max(i_r - 5, 0)
        d = np.hypot(
            ends_w[:, None, 0] - path[None, lo:, 0], ends_w[:, None, 1] - path[None, lo:, 1]
        )
        j = np.argmin(d, axis=1)
        return d[np.arange(len(ends_w)), j] + remaining[lo + j]

    # -- one cycle ----------------------------------------------------------------------
    def plan(
        self,
        t: float,
        pose: np.ndarray,
        velocity: np.ndarray,
        egocircle: EgoCircle,
        global_path: np.ndarray | None,
        goal: np.ndarray,
        cost_to_go=None,
    ) -> LocalResult:
        """One local-planning cycle; `velocity` is the body velocity (v, w).

        `cost_to_go`, if given, maps world points (K, 2) to the global planner's
        navigation function (cost to the goal around the known obstacles); it
        replaces the along-the-path estimate for band ends where it is finite."""
        p = self._params
        sp = self.spec
        rb = self.robot
        pose = np.asarray(pose, dtype=float).reshape(3)
        radius = float(p.max_depth)
        goal_r = _to_robot(pose, np.asarray(goal, dtype=float)[:2])
        if np.hypot(*goal_r) <= sp.goal_tolerance:
            return self._empty(True, "goal reached")
        ranges = egocircle.ranges(radius)
        gaps = find_gaps(ranges, radius, rb.radius, sp.gap_max_width)
        pts = np.ascontiguousarray(egocircle.points(radius), dtype=float).reshape(-1, 2)
        half = radius + 1.0
        cell = float(sp.hash_cell)
        sorted_pts, start, nx = _teb.build_hash(pts, half, cell)

        # seeds: index 0 = global-plan class, then one per gap
        gseed, i_r = self._global_seed(pose, global_path, goal, radius)
        gap_ids = self._match_classes(pose, gaps)
        classes = [GLOBAL_CLASS] + gap_ids
        P = int(sp.max_band_poses)
        C = 1 + len(gaps)
        bands = np.zeros((C, P, 2))
        n = np.zeros(C, dtype=np.int64)
        if len(gseed) < 2 or np.hypot(*(gseed[-1] - gseed[0])) < 1e-6:
            gseed = np.array([[0.0, 0.0], [1e-3, 0.0]])
        band = _resample(gseed, sp.band_spacing, P)
        bands[0, : len(band)] = band
        n[0] = len(band)
        if gaps:
            # gap seeds are straight lines from the robot to the gap goal
            g = np.array([gap.goal for gap in gaps])
            length = np.hypot(g[:, 0], g[:, 1])
            cnt = np.clip(np.ceil(length / sp.band_spacing - 1e-9).astype(np.int64) + 1, 2, P)
            frac = np.minimum(np.arange(P)[None, :] / (cnt[:, None] - 1.0), 1.0)
            bands[1:] = frac[:, :, None] * g[:, None, :]
            n[1:] = cnt
        v0 = float(np.asarray(velocity, dtype=float).reshape(-1)[0])
        # TEB measures obstacle distances from the footprint model: with the
        # circular footprint, centre distances are offset by the robot radius.
        offset = rb.radius if sp.footprint_model == "circular" else 0.0
        d_min = float(sp.min_obstacle_dist) + offset
        d_inf = float(p.inflation_dist) + offset
        _teb.optimise(
            bands, n, sorted_pts, start, nx, half, cell, radius, int(sp.optimisation_iterations),
            sp.weight_time, sp.weight_obstacle, sp.weight_inflation, sp.weight_kinematics_nh,
            rb.max_v, d_min, d_inf, sp.max_step,
        )  # fmt: skip
        T, obst, infl, clear, dts, th = _teb.evaluate(
            bands, n, sorted_pts, start, nx, half, cell,
            v0, rb.max_v, rb.max_w, rb.acc_v, d_min, d_inf, sp.weight_obstacle, sp.weight_inflation,
        )  # fmt: skip
        ends_w = _to_world(pose, bands[np.arange(C), n - 1])
        ctg = self._cost_to_go(ends_w, global_path, i_r, goal)
        if cost_to_go is not None:
            nav = np.asarray(cost_to_go(ends_w), dtype=float)
            # An end on an inscribed cell has no field value: along-the-path estimate
            # plus a detour allowance.
            ctg = np.where(np.isfinite(nav), nav, ctg + sp.unreachable_end_penalty)
        raw = T + sp.selection_obst_cost_scale * (obst + infl) + ctg / rb.max_v

        # selection (TEB homotopy-class planner)
        costs = raw.copy()
        cur_idx = classes.index(self._current) if self._current in classes else -1
        if cur_idx >= 0:
            costs[cur_idx] *= p.selection_cost_hysteresis
        costs[0] *= p.selection_prefer_initial_plan
        best = int(np.argmin(costs))
        reason = "lowest cost"
        if cur_idx >= 0 and best != cur_idx and t - self._last_switch < p.switching_blocking_period:
            best = cur_idx
            reason = "switch blocked"
        switched = classes[best] != self._current
        if switched:
            self._last_switch = t
        was_following = self._current is not None
        self._current = classes[best]

        world = np.concatenate([_to_world(pose, bands), (pose[2] + th)[:, :, None]], axis=2)
        cands = [world[c, : n[c]] for c in range(C)]
        result = LocalResult(
            v=0.0, w=0.0, feasible=True, candidates=cands, costs=costs, selected=best,
            gaps=gaps, switched=switched and was_following, reason=reason, classes=classes,
            raw_costs=raw, clearance=clear,
        )  # fmt: skip

        hit = _teb.first_collision(
            bands[best, : n[best]], int(p.feasibility_check_no_poses),
            sorted_pts, start, nx, half, cell, rb.radius + sp.footprint_padding,
        )  # fmt: skip
        if hit >= 0:
            self.reset()
            result.feasible = False
            result.reason = f"infeasible: pose {hit} of the selected trajectory collides"
            return result
        w0 = float(np.asarray(velocity, dtype=float).reshape(-1)[1])
        result.v, result.w = self._command(bands[best], int(n[best]), dts[best, 0], v0, w0)
        return result

    def _command(
        self, band: np.ndarray, n: int, dt0: float, v0: float, w0: float
    ) -> tuple[float, float]:
        rb = self.robot
        x1, y1 = band[1]
        chord = float(np.hypot(x1, y1))
        if chord < 1e-6:
            return 0.0, 0.0
        phi = float(np.arctan2(y1, x1))
        # Heading to a point a little ahead on the band, robust to the optimiser
        # nudging pose 1 around when an obstacle is close.
        reach = np.hypot(band[:n, 0], band[:n, 1])
        k = int(np.argmax(reach >= self.spec.turn_lookahead)) if np.any(reach >= self.spec.turn_lookahead) else n - 1
        ahead = float(np.arctan2(band[k, 1], band[k, 0]))
        if abs(ahead) > 0.5 * np.pi:  # the band leaves behind the robot: turn in place
            # Keep the turning direction while the target stays roughly behind,
            # so the robot does not dither around +-pi.
            if self._turn_dir != 0 and abs(ahead) > 0.75 * np.pi:
                direction = self._turn_dir
            else:
                direction = 1 if ahead > 0 else -1
            self._turn_dir = direction
            return 0.0, float(direction * rb.max_w)
        self._turn_dir = 0
        arc = chord if abs(phi) < 1e-6 else chord * phi / np.sin(phi)
        v = arc / max(dt0, 1e-3)
        w = 2.0 * phi / max(dt0, 1e-3)
        # keep the curvature while meeting the limits
        scale = min(1.0, rb.max_v / max(v, 1e-9), rb.max_w / max(abs(w), 1e-9))
        period = 1.0 / self.spec.local_rate
        v_hi = max(v0, 0.0) + rb.acc_v * period
        if v * scale > v_hi:
            scale = v_hi / v
        # Slow down in sharp turns: the 60 deg sensor has not seen where a tight
        # arc goes (TEB's limits come from its acceleration constraints; ours from
        # the turn rate), so at the full turn rate the robot nearly turns in place.
        v_turn = rb.max_v * max(self.spec.turn_speed_floor, 1.0 - abs(w * scale) / rb.max_w)
        if v * scale > v_turn:
            scale = v_turn / v
        # A turn rate the robot cannot reach within one cycle would leave it on a
        # wider arc than the band's: slow down instead, keeping the curvature.
        w_lo, w_hi = w0 - rb.acc_w * period, w0 + rb.acc_w * period
        ws = w * scale
        if ws > w_hi > 0.0:
            scale *= w_hi / ws
        elif ws < w_lo < 0.0:
            scale *= w_lo / ws
        return float(v * scale), float(w * scale)

    def _empty(self, feasible: bool, reason: str) -> LocalResult:
        return LocalResult(
            v=0.0, w=0.0, feasible=feasible, candidates=[], costs=np.zeros(0), selected=-1,
            gaps=[], switched=False, reason=reason,
        )  # fmt: skip
