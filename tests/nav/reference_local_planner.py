"""The local planner's cycle as Python glue around the kernels: the implementation
the compiled `_local_cycle.cycle` replaced, kept as the reference it must match
float for float (tests/nav/test_local_cycle.py)."""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from navtuner_cli.nav import _local_cycle as _lc
from navtuner_cli.nav import _teb
from navtuner_cli.nav.egocircle import EgoCircle
from navtuner_cli.nav.gaps import Gap, find_gaps
from navtuner_cli.params import Params
from navtuner_cli.spec import PlannerSpec, RobotSpec

GLOBAL_CLASS = 0


@dataclass
class LocalResult:
    v: float
    w: float
    feasible: bool
    candidates: list
    costs: np.ndarray
    selected: int
    gaps: list
    switched: bool
    reason: str
    classes: list = field(default_factory=list)
    raw_costs: np.ndarray = field(default_factory=lambda: np.zeros(0))
    clearance: np.ndarray = field(default_factory=lambda: np.zeros(0))


def _to_robot(pose: np.ndarray, xy: np.ndarray) -> np.ndarray:
    c, s = np.cos(pose[2]), np.sin(pose[2])
    d = np.asarray(xy, dtype=float) - pose[:2]
    out = np.empty(d.shape)
    out[..., 0] = c * d[..., 0] + s * d[..., 1]
    out[..., 1] = -s * d[..., 0] + c * d[..., 1]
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
            g = _lc.points_to_robot(self._class_goals, pose[0], pose[1], c, s)
            ang = _lc.atan2_many(g[:, 1].copy(), g[:, 0].copy())
            bounds = np.array([(gap.right, gap.left) for gap in gaps], dtype=np.int64)
            ci, k = _lc.class_pairs(ang, bounds, n_bins, 2 * np.pi / n_bins, margin)
            if ci.size:
                dang = _lc.atan2_many(goals[k, 1], goals[k, 0]) - ang[ci]
                diff = np.abs(_lc.atan2_many(np.sin(dang), np.cos(dang)))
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
        goals_w = _lc.points_to_world(goals, pose[0], pose[1], c, s)
        self._class_goals = goals_w
        self._classes = list(zip(ids, goals_w, strict=True))
        return ids

    # -- global-plan candidate --------------------------------------------------------
    def _global_seed(self, pose, global_path, goal, radius, c, s):
        if global_path is None or len(global_path) < 2:
            poly = np.vstack([[0.0, 0.0], _to_robot(pose, np.asarray(goal, float)[:2])])
            return _cut_at_radius(poly, radius), None
        path = np.ascontiguousarray(np.asarray(global_path, dtype=float)[:, :2])
        i_r, poly, cut = _lc.path_ahead(path, pose[0], pose[1], c, s, radius)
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
        band = _lc.resample(np.ascontiguousarray(gseed), float(sp.band_spacing), P)
        bands[0, : len(band)] = band
        n[0] = len(band)
        if gaps:
            _lc.seed_gap_bands(bands, n, goals, float(sp.band_spacing))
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
        world = _lc.world_poses(bands, th, pose[0], pose[1], pose[2], c, s)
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
