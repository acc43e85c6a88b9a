"""The compiled local-planning cycle equals the Python implementation it replaced,
float for float, cycle after cycle, state included (class ids, followed class,
switch time, turning direction)."""

import numpy as np
import pytest

from navtuner_cli.config import load_spec
from navtuner_cli.experiment.episode import simulate
from navtuner_cli.nav import _numba_search
from navtuner_cli.nav import navigator as navigator_mod
from navtuner_cli.nav.egocircle import EgoCircle
from navtuner_cli.nav.local_planner import LocalPlanner
from navtuner_cli.params import Params
from navtuner_cli.spec import PlannerSpec, RobotSpec
from tests.nav import reference_local_planner as ref

FIELDS = ("v", "w", "feasible", "selected", "switched", "reason", "classes")
ARRAYS = ("costs", "raw_costs", "clearance")


def assert_same(new, old):
    for k in FIELDS:
        assert getattr(new, k) == getattr(old, k), k
    for k in ARRAYS:
        np.testing.assert_array_equal(getattr(new, k), getattr(old, k), err_msg=k)
    assert len(new.candidates) == len(old.candidates)
    for a, b in zip(new.candidates, old.candidates, strict=True):
        np.testing.assert_array_equal(a, b)
    assert len(new.gaps) == len(old.gaps)
    for a, b in zip(new.gaps, old.gaps, strict=True):
        assert (a.left, a.right, a.goal_bin, a.kind, a.n_bins) == (
            b.left,
            b.right,
            b.goal_bin,
            b.kind,
            b.n_bins,
        )
        for name in ("goal", "left_point", "right_point"):
            np.testing.assert_array_equal(getattr(a, name), getattr(b, name))


class Twin(LocalPlanner):
    """The compiled planner, checked against the reference on every call."""

    checked = 0

    def __init__(self, planner, robot, params):
        super().__init__(planner, robot, params)
        self.reference = ref.LocalPlanner(planner, robot, params)

    def set_params(self, params):
        super().set_params(params)
        if hasattr(self, "reference"):
            self.reference.set_params(params)

    def plan(self, t, pose, velocity, egocircle, global_path, goal, field=None):
        cost_to_go = None
        if field is not None:
            values, ox, oy, res, nx, ny = field

            def cost_to_go(xy):
                return _numba_search.field_at(
                    np.asarray(xy, float).reshape(-1, 2), values, ox, oy, res, nx, ny
                )

        old = self.reference.plan(
            t, pose, velocity, egocircle, global_path, goal, cost_to_go=cost_to_go
        )
        new = super().plan(t, pose, velocity, egocircle, global_path, goal, field=field)
        assert_same(new, old)
        assert (self._current, self._last_switch, self._turn_dir, self._next_id) == (
            self.reference._current, self.reference._last_switch, self.reference._turn_dir, self.reference._next_id,
        )  # fmt: skip
        assert [c for c, _ in self._classes] == [c for c, _ in self.reference._classes]
        np.testing.assert_array_equal(self._class_goals, self.reference._class_goals)
        Twin.checked += 1
        return new


@pytest.mark.parametrize(
    "overrides",
    [
        ["obstacles.rho=0.75", "seed=0"],
        ["obstacles.rho=1.5", "seed=1", "tuner.params.max_depth=1.5"],
        [
            "obstacles.rho=0.75", "seed=2", "tuner.params.selection_cost_hysteresis=1.4",
            "tuner.params.selection_prefer_initial_plan=0.25", "tuner.params.switching_blocking_period=2.0",
            "tuner.params.inflation_dist=0.6", "tuner.params.feasibility_check_no_poses=15",
        ],
        ["obstacles.rho=1.0", "seed=3", "planner.footprint_model=circular", "planner.static_in_egocircle=false"],
    ],
)  # fmt: skip
def test_compiled_cycle_equals_reference_through_an_episode(monkeypatch, overrides):
    monkeypatch.setattr(navigator_mod, "LocalPlanner", Twin)
    Twin.checked = 0
    spec = load_spec(["world=maze", "obstacles.fraction=1.0", "episode.timeout=40", *overrides])
    run = simulate(spec)
    assert Twin.checked >= 20  # every cycle until the episode ended went through both
    assert run.result.outcome in {"success", "collision", "timeout"}


def _planner(**params):
    return LocalPlanner(PlannerSpec(), RobotSpec(), Params(**params)), ref.LocalPlanner(
        PlannerSpec(), RobotSpec(), Params(**params)
    )


def test_compiled_cycle_equals_reference_on_random_scenes():
    """Random obstacle clouds, poses, paths (or none) and goals, including the goal
    reached, a path of one point, and scenes that leave nothing feasible."""
    rng = np.random.default_rng(7)
    new, old = _planner(switching_blocking_period=0.4, selection_cost_hysteresis=0.35)
    infeasible = 0
    for i in range(150):
        pose = np.array([rng.uniform(-1, 1), rng.uniform(-1, 1), rng.uniform(-np.pi, np.pi)])
        eg = EgoCircle(512, max_range=5.5)
        k = int(rng.integers(0, 400))
        pts = rng.uniform(-4, 4, size=(k, 2))
        pts = pts[np.hypot(*pts.T) > rng.uniform(0.1, 0.6)]
        r = np.hypot(*pts.T)
        a = np.arctan2(pts[:, 1], pts[:, 0])
        eg.update(np.zeros(3), r, a, 5.5)
        if i % 3 == 0:
            eg.set_static(rng.uniform(-3, 3, size=(int(rng.integers(0, 60)), 2)))
        goal = pose[:2] + rng.uniform(-6, 6, size=2)
        if i % 17 == 0:
            goal = pose[:2] + 0.05
        kind = i % 4
        path = None if kind == 0 else np.linspace(pose[:2], goal, int(rng.integers(1, 80)))
        vel = np.array([rng.uniform(0, 0.5), rng.uniform(-1, 1)])
        t = 0.2 * i
        a_res = old.plan(t, pose, vel, eg, path, goal)
        b_res = new.plan(t, pose, vel, eg, path, goal)
        assert_same(b_res, a_res)
        infeasible += not a_res.feasible
        assert (new._current, new._last_switch, new._turn_dir, new._next_id) == (
            old._current, old._last_switch, old._turn_dir, old._next_id,
        )  # fmt: skip
    assert infeasible > 0  # the scenes reached the reset branch too
