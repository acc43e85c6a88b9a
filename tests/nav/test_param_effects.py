"""Each tunable parameter changes the local planner's behaviour in the direction
REFERENCE section 2 describes, on crafted scenes. f_GP (`planner_frequency`) is the
navigator's global replanning rate and is not read by the local planner."""

import numpy as np
import pytest

from navtuner_cli.nav.egocircle import EgoCircle
from navtuner_cli.nav.local_planner import GLOBAL_CLASS, LocalPlanner
from navtuner_cli.params import Params
from navtuner_cli.spec import PlannerSpec, RobotSpec

ALL = -np.pi + (np.arange(1024) + 0.5) * 2 * np.pi / 1024  # a 360 deg scan fills the circle
GOAL = np.array([6.0, 0.0])
PATH = np.linspace([0.0, 0.0], GOAL, 121)
ORIGIN = np.zeros(3)


def scan360(obstacles):
    r = np.full(len(ALL), 6.5)
    for cx, cy, rad in obstacles:
        proj = cx * np.cos(ALL) + cy * np.sin(ALL)
        disc = rad * rad - (cx * cx + cy * cy - proj**2)
        t = proj - np.sqrt(np.maximum(disc, 0.0))
        r = np.where((disc >= 0) & (t > 0), np.minimum(r, t), r)
    return r


def ego(obstacles):
    eg = EgoCircle()
    eg.update(ORIGIN, scan360(obstacles), ALL, 5.5)
    return eg


def planner(**params):
    return LocalPlanner(PlannerSpec(), RobotSpec(), Params(**params))


def plan(lp, obstacles, t=0.0):
    return lp.plan(t, ORIGIN, np.zeros(2), ego(obstacles), PATH, GOAL)


# A 0.3 m cylinder 1.5 m ahead: two similar passes; moving it 6 cm sideways makes the
# other pass about 3 % cheaper.
LEFT_CHEAPER = [(1.5, -0.06, 0.3)]
RIGHT_CHEAPER = [(1.5, 0.06, 0.3)]


def side(res):
    return np.sign(res.candidates[res.selected][-1, 1])


def test_max_depth_bounds_gaps_and_band_length():
    obs = [(1.2, 0.4, 0.15), (2.2, -1.0, 0.15), (2.6, 1.4, 0.15), (3.9, -0.2, 0.15),
           (4.2, 1.2, 0.15), (4.5, -2.0, 0.15)]  # fmt: skip
    counts = []
    for d_la in (1.5, 3.0, 5.0):
        res = plan(planner(max_depth=d_la), obs)
        counts.append(len(res.gaps))
        reach = max(np.hypot(*c[:, :2].T).max() for c in res.candidates)
        assert reach <= d_la + 1e-9  # local paths never extend past d_LA
        assert len(res.candidates) == 1 + len(res.gaps)
    assert counts[0] < counts[1] < counts[2]


@pytest.mark.parametrize("hysteresis,keeps", [(0.175, True), (0.7, True), (1.4, False)])
def test_hysteresis_below_one_keeps_the_current_candidate(hysteresis, keeps):
    lp = planner(selection_cost_hysteresis=hysteresis)
    first = plan(lp, LEFT_CHEAPER)
    assert side(first) == 1
    second = plan(lp, RIGHT_CHEAPER, t=0.2)
    assert (side(second) == 1) == keeps
    assert second.switched != keeps


def test_hysteresis_scales_the_followed_candidate_cost():
    lp = planner(selection_cost_hysteresis=0.35)
    first = plan(lp, LEFT_CHEAPER)
    second = plan(lp, RIGHT_CHEAPER, t=0.2)
    k = second.classes.index(first.classes[first.selected])
    assert np.isclose(second.costs[k], 0.35 * second.raw_costs[k])


def test_blocking_period_refuses_a_switch_until_it_has_passed():
    lp = planner(selection_cost_hysteresis=1.0, switching_blocking_period=1.0)
    first = plan(lp, LEFT_CHEAPER, t=0.0)
    blocked = plan(lp, RIGHT_CHEAPER, t=0.2)
    assert side(first) == 1 and side(blocked) == 1
    assert blocked.reason == "switch blocked" and not blocked.switched
    later = plan(lp, RIGHT_CHEAPER, t=1.2)
    assert side(later) == -1 and later.switched
    # without a blocking period the switch happens at once
    lp = planner(selection_cost_hysteresis=1.0, switching_blocking_period=0.0)
    plan(lp, LEFT_CHEAPER, t=0.0)
    assert side(plan(lp, RIGHT_CHEAPER, t=0.2)) == -1


# A 0.15 m cylinder 0.18 m beside the straight global path: the global-plan band must
# bend, which makes it dearer than the best gap candidate.
NEAR_PATH = [(1.5, 0.18, 0.15), (2.5, -1.0, 0.15)]


def test_prefer_initial_plan_below_one_favours_the_global_plan_class():
    chosen = {}
    for f in (0.95, 0.75, 0.5, 0.25, 0.0):
        res = plan(planner(selection_prefer_initial_plan=f), NEAR_PATH)
        chosen[f] = res.classes[res.selected]
        others = np.delete(res.raw_costs, 0).min()
        assert (chosen[f] == GLOBAL_CLASS) == (f * res.raw_costs[0] < others)
    assert chosen[0.95] != GLOBAL_CLASS
    assert chosen[0.25] == GLOBAL_CLASS and chosen[0.0] == GLOBAL_CLASS


def test_inflation_dist_above_min_obstacle_dist_pushes_the_band_away():
    obs = [(1.5, 0.5, 0.15)]  # 0.35 m from the straight global path
    clear = {}
    for d in (0.1, 0.2, 0.4, 0.8):
        res = plan(planner(inflation_dist=d, selection_prefer_initial_plan=0.0), obs)
        assert res.selected == 0
        clear[d] = res.clearance[0]
    # below min_obstacle_dist (0.21 m) the inflation distance changes nothing
    assert np.isclose(clear[0.1], clear[0.2])
    assert clear[0.4] > clear[0.2] and clear[0.8] > clear[0.4] + 0.1


def test_more_feasibility_poses_catch_a_collision_further_ahead():
    # a row of posts 1.3 m ahead across the global path; prefer_initial 0 forces the
    # global-plan class, whose band cannot get past the row
    wall = [(1.3, y, 0.1) for y in np.arange(-0.6, 0.61, 0.1)]
    out = {}
    for n in (1, 2, 5, 10, 20):
        res = plan(planner(selection_prefer_initial_plan=0.0, feasibility_check_no_poses=n), wall)
        assert res.selected == 0
        out[n] = res.feasible
        if not res.feasible:
            assert res.v == 0.0 and res.w == 0.0
    assert out == {1: True, 2: True, 5: True, 10: False, 20: False}


def test_planner_frequency_is_not_read_by_the_local_planner():
    a = plan(planner(planner_frequency=1 / 16), NEAR_PATH)
    b = plan(planner(planner_frequency=1.0), NEAR_PATH)
    assert np.allclose(a.raw_costs, b.raw_costs) and (a.v, a.w) == (b.v, b.w)
