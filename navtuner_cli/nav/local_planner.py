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
   The cost-to-go enters relative to the smallest among the candidates: TEB's
   bands share one local goal, so its selection factors act on local costs only.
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

import math
from dataclasses import dataclass, field

import numpy as np
from numba import njit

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
    out = np.empty(d.shape)
    out[..., 0] = c * d[..., 0] + s * d[..., 1]
    out[..., 1] = -s * d[..., 0] + c * d[..., 1]
    return out


@njit(cache=True)
def _path_ahead(path, px, py, c, s, radius):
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
def _atan2(y, x):
    """Element-wise arctan2 with the C library's atan2 (what compiled code computes;
    numpy's own vectorised arctan2 can differ from it in the last bit)."""
    out = np.empty(y.shape[0])
    for i in range(y.shape[0]):
        out[i] = np.arctan2(y[i], x[i])
    return out


@njit(cache=True)
def _points_to_robot(xy, x0, y0, c, s):
    """`_to_robot` of (K, 2) points, `c`, `s` the cosine and sine of the robot heading."""
    out = np.empty((xy.shape[0], 2))
    for i in range(xy.shape[0]):
        dx = xy[i, 0] - x0
        dy = xy[i, 1] - y0
        out[i, 0] = c * dx + s * dy
        out[i, 1] = -s * dx + c * dy
    return out


@njit(cache=True)
def _points_to_world(xy, x0, y0, c, s):
    """World coordinates of (K, 2) robot-frame points."""
    out = np.empty((xy.shape[0], 2))
    for i in range(xy.shape[0]):
        out[i, 0] = x0 + c * xy[i, 0] - s * xy[i, 1]
        out[i, 1] = y0 + s * xy[i, 0] + c * xy[i, 1]
    return out


@njit(cache=True)
def _class_pairs(ang, bounds, n_bins, width, margin):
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
def _seed_gap_bands(bands, n, goals, spacing):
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
def _world_poses(bands, th, x0, y0, yaw, c, s):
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
def _interp(x, xp, fp):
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
def _resample(poly, spacing, max_poses):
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
    out[:, 0] = _interp(s, cum, poly[:, 0].copy())
    out[:, 1] = _interp(s, cum, poly[:, 1].copy())
    return out


def _cut_at_radius(path_r: np.ndarray, radius: float, k: int | None = None) -> np.ndarray:
    """The prefix of a robot-frame polyline inside the circle, ended on the circle
    (`k`, if known: the index of its first point at least `radius` from the origin,
    -1 if none)."""
    if k is None:
        r = np.hypot(path_r[:, 0], path_r[:, 1])
        out = np.flatnonzero(r >= radius)
        k = int(out[0]) if out.size else -1
    if k < 0:
        return path_r
    if k == 0:
        return path_r[:1] * (radius / max(np.hypot(path_r[0, 0], path_r[0, 1]), 1e-9))
    a, b = path_r[k - 1], path_r[k]
    # the point where the segment a-b crosses the circle
    d = b - a
    qa = d[0] * d[0] + d[1] * d[1]
    qb = 2.0 * (a[0] * d[0] + a[1] * d[1])
    qc = (a[0] * a[0] + a[1] * a[1]) - radius * radius
    t = (-qb + np.sqrt(max(qb * qb - 4 * qa * qc, 0.0))) / (2 * qa) if qa > 0 else 0.0
    out = path_r[: k + 1].copy()
    out[k] = a + min(max(t, 0.0), 1.0) * d
    return out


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
        self._class_goals = np.zeros((0, 2))  # the same goals stacked
        self._current: int | None = None
        self._last_switch = -np.inf
        self._turn_dir = 0

    # -- candidate classes ------------------------------------------------------------
    def _match_classes(
        self, pose: np.ndarray, gaps: list[Gap], goals: np.ndarray, c: float, s: float
    ) -> list[int]:
        """Class ids of the gaps (`goals`: their (G, 2) robot-frame goals; `c`, `s`: the
        cosine and sine of the robot heading)."""
        n_bins = gaps[0].n_bins if gaps else 512
        margin = int(self.spec.class_match_margin)
        ids = [-1] * len(gaps)
        if self._classes and gaps:
            g = _points_to_robot(self._class_goals, pose[0], pose[1], c, s)
            ang = _atan2(g[:, 1].copy(), g[:, 0].copy())
            bounds = np.array([(gap.right, gap.left) for gap in gaps], dtype=np.int64)
            ci, k = _class_pairs(ang, bounds, n_bins, 2 * np.pi / n_bins, margin)
            if ci.size:
                dang = _atan2(goals[k, 1], goals[k, 0]) - ang[ci]
                diff = np.abs(_atan2(np.sin(dang), np.cos(dang)))
                cid = np.array([c for c, _ in self._classes])[ci]
                used = set()
                # nearest goal angle first (ties: lower gap index, then lower class id)
                for q in np.lexsort((cid, k, diff)).tolist():
                    kq, cq = int(k[q]), int(cid[q])
                    if ids[kq] < 0 and cq not in used:
                        ids[kq] = cq
                        used.add(cq)
        for k in range(len(gaps)):
            if ids[k] < 0:
                ids[k] = self._next_id
                self._next_id += 1
        goals_w = _points_to_world(goals, pose[0], pose[1], c, s)
        self._class_goals = goals_w
        self._classes = list(zip(ids, goals_w, strict=True))
        return ids

    # -- global-plan candidate --------------------------------------------------------
    def _global_seed(self, pose, global_path, goal, radius, c, s):
        if global_path is None or len(global_path) < 2:
            poly = np.vstack([[0.0, 0.0], _to_robot(pose, np.asarray(goal, float)[:2])])
            return _cut_at_radius(poly, radius), None
        path = np.ascontiguousarray(np.asarray(global_path, dtype=float)[:, :2])
        i_r, poly, cut = _path_ahead(path, pose[0], pose[1], c, s, radius)
        if radius <= 0.0:
            cut = 0  # the robot itself lies outside such a circle
        return _cut_at_radius(poly, radius, int(cut)), int(i_r)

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
        c, s = float(np.cos(pose[2])), float(np.sin(pose[2]))
        goal = np.asarray(goal, dtype=float)[:2]
        dx, dy = float(goal[0] - pose[0]), float(goal[1] - pose[1])
        if np.hypot(c * dx + s * dy, -s * dx + c * dy) <= sp.goal_tolerance:
            return self._empty(True, "goal reached")
        ranges = egocircle.ranges(radius)
        gaps = find_gaps(ranges, radius, rb.radius, sp.gap_max_width)
        pts = np.ascontiguousarray(egocircle.points(radius), dtype=float).reshape(-1, 2)
        half = radius + 1.0
        cell = float(sp.hash_cell)
        sorted_pts, start, nx = _teb.build_hash(pts, half, cell)

        # seeds: index 0 = global-plan class, then one per gap
        gseed, i_r = self._global_seed(pose, global_path, goal, radius, c, s)
        goals = np.array([gap.goal for gap in gaps]).reshape(-1, 2)
        gap_ids = self._match_classes(pose, gaps, goals, c, s)
        classes = [GLOBAL_CLASS] + gap_ids
        P = int(sp.max_band_poses)
        C = 1 + len(gaps)
        bands = np.zeros((C, P, 2))
        n = np.zeros(C, dtype=np.int64)
        if len(gseed) < 2 or np.hypot(*(gseed[-1] - gseed[0])) < 1e-6:
            gseed = np.array([[0.0, 0.0], [1e-3, 0.0]])
        band = _resample(np.ascontiguousarray(gseed), float(sp.band_spacing), P)
        bands[0, : len(band)] = band
        n[0] = len(band)
        if gaps:
            _seed_gap_bands(bands, n, goals, float(sp.band_spacing))
        vel = np.asarray(velocity, dtype=float).reshape(-1)
        v0, w0 = float(vel[0]), float(vel[1])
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
        world = _world_poses(bands, th, pose[0], pose[1], pose[2], c, s)
        ends_w = world[np.arange(C), n - 1, :2]
        if cost_to_go is not None:
            ctg = np.asarray(cost_to_go(ends_w), dtype=float)
            off = ~np.isfinite(ctg)
            if off.any():
                # An end on an inscribed cell has no field value: along-the-path estimate
                # plus a detour allowance (rows are independent: only those are computed).
                ctg = ctg.copy()
                est = self._cost_to_go(ends_w[off], global_path, i_r, goal)
                ctg[off] = est + sp.unreachable_end_penalty
        else:
            ctg = self._cost_to_go(ends_w, global_path, i_r, goal)
        # Progress is priced relative to the best-placed band end. TEB compares
        # bands that share one local goal; adding the full cost-to-go (tens of
        # seconds, nearly equal for every band) would make the multiplicative
        # selection factors act on it and keep a candidate heading away from the
        # goal selected for ever under hysteresis < 1.
        ctg = ctg - ctg.min() if np.isfinite(ctg).any() else ctg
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

        cands = [world[k, :m] for k, m in enumerate(n.tolist())]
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
        phi = math.atan2(y1, x1)
        # Heading to a point a little ahead on the band, robust to the optimiser
        # nudging pose 1 around when an obstacle is close.
        reach = np.hypot(band[:n, 0], band[:n, 1])
        far = reach >= self.spec.turn_lookahead
        k = int(np.argmax(far)) if far.any() else n - 1
        ahead = math.atan2(band[k, 1], band[k, 0])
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
