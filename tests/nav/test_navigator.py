"""Navigator glue: map points for the local planner, the blocked-path event, recovery."""

from __future__ import annotations

import numpy as np
import pytest

from navtuner_cli.nav.egocircle import _boundary_points
from navtuner_cli.nav.navigator import Navigator
from navtuner_cli.params import Params
from navtuner_cli.spec import PlannerSpec, RobotSpec
from navtuner_cli.worlds.grid import Grid


def _room(lethal_cells=(), n=80, res=0.05) -> Grid:
    data = np.zeros((n, n), dtype=bool)
    for iy, ix in lethal_cells:
        data[iy, ix] = True
    return Grid(data=data, origin=(0.0, 0.0), resolution=res)


def test_boundary_points_lie_on_the_free_faces_of_lethal_cells():
    grid = _room([(10, 10)])
    # One lethal cell [0.5, 0.55] x [0.5, 0.55] with all four faces free: the
    # opposite shifts cancel and the point stays at its centre.
    pts = _boundary_points(grid.data, 0.0, 0.0, 0.05, 0.0, 0.0, 0.0, 2.0)
    assert pts == pytest.approx(np.array([[0.525, 0.525]]))
    # A wall segment along x: its cells have a free south and north face only at
    # the ends (interior cells: east/west neighbours are lethal).
    wall = _room([(20, ix) for ix in range(5, 15)])
    pts = _boundary_points(wall.data, 0.0, 0.0, 0.05, 0.5, 0.5, 0.0, 3.0)
    assert len(pts) == 10
    interior = pts[1:-1]
    assert interior[:, 1] == pytest.approx(np.full(8, 1.025 - 0.5))  # free N and S cancel
    assert pts[0, 0] == pytest.approx(0.25 - 0.5)  # west end cell: moved onto its west face
    assert pts[-1, 0] == pytest.approx(0.75 - 0.5)  # east end cell: onto its east face


def test_boundary_points_are_robot_frame_and_clipped_to_the_radius():
    grid = _room([(40, 60)])  # cell centre (3.025, 2.025)
    near = _boundary_points(grid.data, 0.0, 0.0, 0.05, 2.025, 2.025, np.pi / 2, 1.5)
    assert near == pytest.approx(
        np.array([[0.0, -1.0]])
    )  # the robot faces +y: the cell is on its right
    assert len(_boundary_points(grid.data, 0.0, 0.0, 0.05, 0.0, 0.0, 0.0, 1.5)) == 0


def _navigator(grid: Grid, goal=(3.5, 2.0), **params) -> Navigator:
    return Navigator(grid, goal, PlannerSpec(), RobotSpec(), Params(**params), range_max=5.5)


def test_only_a_blockage_within_the_look_ahead_triggers_an_immediate_replan():
    import dataclasses

    nav = Navigator(
        _room(), (3.8, 0.5), dataclasses.replace(PlannerSpec(), blocked_replan_range=-1.0),
        RobotSpec(), Params(max_depth=1.0, planner_frequency=1 / 16), range_max=5.5,
    )  # fmt: skip
    pose = np.array([0.3, 0.5, 0.0])
    no_scan = np.full(3, 6.5), np.array([-0.1, 0.0, 0.1])
    assert nav.step(0.0, pose, np.zeros(2), *no_scan).replanned
    # An obstacle 3 m ahead (beyond d_LA = 1 m) lands on the path: no replan yet.
    far = np.array([6.5, 3.0, 6.5])
    assert nav.step(0.2, pose, np.zeros(2), far, no_scan[1]).replan_reason == ""
    # One 0.6 m ahead blocks the part the local planner looks at: replan now.
    near = np.array([6.5, 0.6, 6.5])
    assert nav.step(0.4, pose, np.zeros(2), near, no_scan[1]).replan_reason == "blocked"


def test_recovery_backs_away_or_turns_when_the_footprint_is_too_close():
    nav = _navigator(_room())
    robot_r = nav.robot.radius
    ahead = np.array([[robot_r + 0.005, 0.0]])
    nav.egocircle.set_static(ahead)
    v, w, mode = nav._recover(0.0, None)
    assert (mode, w) == ("escape", 0.0) and v < 0
    nav.egocircle.set_static(-ahead)
    v, w, mode = nav._recover(0.2, None)
    assert mode == "escape" and v > 0
    nav.egocircle.set_static(np.array([[0.0, robot_r + 0.005]]))  # on the left: turn
    v, w, mode = nav._recover(0.4, None)
    assert mode == "escape" and v == 0.0 and w != 0.0


def test_recovery_rotates_in_place_after_a_while_without_a_feasible_plan():
    nav = _navigator(_room())
    assert nav._recover(0.0, None)[2] == "stop"
    assert nav._recover(0.5, None)[2] == "stop"
    v, w, mode = nav._recover(1.2, None)
    assert mode == "rotate" and v == 0.0 and w == nav.planner_spec.recovery_turn_rate


def test_set_params_reaches_the_local_planner():
    nav = _navigator(_room())
    new = Params(max_depth=1.5, inflation_dist=0.8)
    nav.set_params(new)
    assert nav.params == new and nav.local_planner.params == new


def test_by_default_a_blockage_waits_for_the_periodic_replan():
    nav = _navigator(_room(), goal=(3.8, 0.5), max_depth=1.0, planner_frequency=1 / 16)
    assert nav.planner_spec.blocked_replan_range == 0.0
    pose, angles = np.array([0.3, 0.5, 0.0]), np.array([-0.1, 0.0, 0.1])
    assert nav.step(0.0, pose, np.zeros(2), np.full(3, 6.5), angles).replanned
    near = np.array([6.5, 0.6, 6.5])
    assert nav.step(0.2, pose, np.zeros(2), near, angles).replan_reason == ""
