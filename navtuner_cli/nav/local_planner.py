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

The cycle itself runs as one compiled call (`_local_cycle.cycle`); this class
holds the state between cycles and wraps the call's arrays into a `LocalResult`.
"""

from __future__ import annotations

import numpy as np

from navtuner_cli.nav import _local_cycle as _lc
from navtuner_cli.nav.egocircle import EgoCircle
from navtuner_cli.nav.gaps import Gap, gaps_from_arrays
from navtuner_cli.params import Params
from navtuner_cli.spec import PlannerSpec, RobotSpec

GLOBAL_CLASS = 0

_REASONS = {False: "lowest cost", True: "switch blocked"}
_NO_PATH = np.zeros((0, 2))  # the path argument of a cycle without a global path
_NO_FIELD = np.zeros(0)  # the field argument of a cycle without a navigation function


class LocalResult:
    """What one cycle chose: the command, the candidates and their costs.

    `candidates` (each (P, 3) world poses; index 0: the global-plan class) and `gaps`
    are built from the cycle's arrays on first access, since most cycles only need
    the command."""

    def __init__(
        self, v=0.0, w=0.0, feasible=True, costs=None, selected=-1, switched=False,
        reason="", classes=(), raw_costs=None, clearance=None, world=None, n=None, gap_arrays=None,
    ):  # fmt: skip
        self.v = float(v)  # [m/s]
        self.w = float(w)  # [rad/s]
        self.feasible = bool(feasible)
        self.costs = np.zeros(0) if costs is None else costs  # (C,) after the selection factors
        self.selected = int(selected)  # index into candidates, -1 if none
        self.switched = bool(switched)
        self.reason = reason
        self.classes = list(classes)  # class id per candidate
        self.raw_costs = np.zeros(0) if raw_costs is None else raw_costs  # before the factors
        self.clearance = np.zeros(0) if clearance is None else clearance  # (C,) min clearance
        self._world, self._n, self._gap_arrays = world, n, gap_arrays
        self._candidates: list[np.ndarray] | None = None
        self._gaps: list[Gap] | None = None

    @property
    def candidates(self) -> list[np.ndarray]:
        if self._candidates is None:
            if self._world is None:
                self._candidates = []
            else:
                self._candidates = [self._world[k, :m] for k, m in enumerate(self._n.tolist())]
        return self._candidates

    @property
    def gaps(self) -> list[Gap]:
        if self._gaps is None:
            self._gaps = [] if self._gap_arrays is None else gaps_from_arrays(*self._gap_arrays)
        return self._gaps


class LocalPlanner:
    """egoTEB-style gap-based local planner (see the module docstring)."""

    def __init__(self, planner: PlannerSpec, robot: RobotSpec, params: Params):
        self.spec = planner
        self.robot = robot
        self._next_id = 1
        self.set_params(params)
        self.reset()

    def set_params(self, params: Params) -> None:
        self._params = params
        self._cfg = self._config(params)

    @property
    def params(self) -> Params:
        return self._params

    def reset(self) -> None:
        self._class_goals = np.zeros((0, 2))  # world-frame goals of the last cycle's gaps
        self._class_ids = np.zeros(0, dtype=np.int64)  # their class ids
        self._current_id = -1  # followed class, -1: none
        self._last_switch = -np.inf
        self._turn_dir = 0

    @property
    def _current(self) -> int | None:
        """The followed class id, None after a reset."""
        return None if self._current_id < 0 else self._current_id

    @property
    def _classes(self) -> list[tuple[int, np.ndarray]]:
        """The classes the next cycle matches gaps against: (id, world-frame goal)."""
        return list(zip(self._class_ids.tolist(), self._class_goals, strict=True))

    def _config(self, p: Params) -> np.ndarray:
        sp, rb = self.spec, self.robot
        # TEB measures obstacle distances from the footprint model: with the
        # circular footprint, centre distances are offset by the robot radius.
        offset = rb.radius if sp.footprint_model == "circular" else 0.0
        cfg = np.empty(_lc.N_CFG)
        cfg[_lc.RADIUS] = float(p.max_depth)
        cfg[_lc.GOAL_TOL] = sp.goal_tolerance
        cfg[_lc.ROBOT_RADIUS] = rb.radius
        cfg[_lc.HASH_CELL] = float(sp.hash_cell)
        cfg[_lc.SPACING] = float(sp.band_spacing)
        cfg[_lc.W_TIME] = sp.weight_time
        cfg[_lc.W_OBST] = sp.weight_obstacle
        cfg[_lc.W_INFL] = sp.weight_inflation
        cfg[_lc.W_NH] = sp.weight_kinematics_nh
        cfg[_lc.MAX_V] = rb.max_v
        cfg[_lc.D_MIN] = float(sp.min_obstacle_dist) + offset
        cfg[_lc.D_INF] = float(p.inflation_dist) + offset
        cfg[_lc.MAX_STEP] = sp.max_step
        cfg[_lc.MAX_W] = rb.max_w
        cfg[_lc.ACC_V] = rb.acc_v
        cfg[_lc.ACC_W] = rb.acc_w
        cfg[_lc.OBST_SCALE] = sp.selection_obst_cost_scale
        cfg[_lc.UNREACHABLE] = sp.unreachable_end_penalty
        cfg[_lc.HYSTERESIS] = p.selection_cost_hysteresis
        cfg[_lc.PREFER_INITIAL] = p.selection_prefer_initial_plan
        cfg[_lc.BLOCKING] = p.switching_blocking_period
        cfg[_lc.FOOTPRINT] = rb.radius + sp.footprint_padding
        cfg[_lc.TURN_LOOKAHEAD] = sp.turn_lookahead
        cfg[_lc.TURN_SPEED_FLOOR] = sp.turn_speed_floor
        cfg[_lc.PERIOD] = 1.0 / sp.local_rate
        return cfg

    # -- one cycle ----------------------------------------------------------------------
    def plan(
        self,
        t: float,
        pose: np.ndarray,
        velocity: np.ndarray,
        egocircle: EgoCircle,
        global_path: np.ndarray | None,
        goal: np.ndarray,
        field=None,
    ) -> LocalResult:
        """One local-planning cycle; `velocity` is the body velocity (v, w).

        `field`, if given, is the global planner's navigation function (cost to the
        goal around the known obstacles) as (values (ny * nx,), origin x, origin y,
        resolution, nx, ny) (`GlobalPlanner.field_lookup`); it replaces the
        along-the-path estimate for band ends where it is finite."""
        sp = self.spec
        pose = np.asarray(pose, dtype=float).reshape(3)
        px, py, yaw = float(pose[0]), float(pose[1]), float(pose[2])
        goal = np.asarray(goal, dtype=float)
        vel = np.asarray(velocity, dtype=float).reshape(-1)
        if global_path is not None and len(global_path) >= 2:
            path = np.ascontiguousarray(np.asarray(global_path, dtype=float)[:, :2])
            has_path = True
        else:
            path, has_path = _NO_PATH, False
        if field is None:
            values, fox, foy, fres, fnx, fny = _NO_FIELD, 0.0, 0.0, 1.0, 0, 0
        else:
            values, fox, foy, fres, fnx, fny = field
        static = egocircle._static
        sxy, sr = egocircle._no_static if static is None else static
        n_bins = egocircle.n_bins
        max_bins = max(int(round(sp.gap_max_width / (2.0 * np.pi / n_bins))), 1)
        p = self._params
        (
            outcome, v, w, hit, best, blocked, switched, was_following,
            n, world, scores, gap_i, gap_f, classes,
            self._class_goals, self._class_ids, self._current_id, self._last_switch,
            self._next_id, self._turn_dir,
        ) = _lc.cycle(
            float(t), px, py, yaw, float(np.cos(yaw)), float(np.sin(yaw)), float(vel[0]), float(vel[1]),
            float(goal[0]), float(goal[1]),
            egocircle._r, egocircle._xy, sr, sxy,
            path, has_path, values, float(fox), float(foy), float(fres), int(fnx), int(fny),
            field is not None,
            self._class_goals, self._class_ids, self._current_id, float(self._last_switch),
            self._next_id, self._turn_dir,
            self._cfg, max_bins, int(sp.max_band_poses), int(sp.optimisation_iterations),
            int(p.feasibility_check_no_poses), int(sp.class_match_margin),
        )  # fmt: skip
        if outcome == _lc.GOAL_REACHED:
            return LocalResult(feasible=True, reason="goal reached")
        result = LocalResult(
            v=v, w=w, feasible=outcome == _lc.FEASIBLE, costs=scores[0], selected=best,
            switched=switched and was_following, reason=_REASONS[bool(blocked)],
            classes=classes.tolist(), raw_costs=scores[1], clearance=scores[2], world=world, n=n,
            gap_arrays=(*gap_i.T, gap_f[:, 0:2], gap_f[:, 2:4], gap_f[:, 4:6], n_bins),
        )  # fmt: skip
        if outcome == _lc.INFEASIBLE:
            result.reason = f"infeasible: pose {hit} of the selected trajectory collides"
        return result
