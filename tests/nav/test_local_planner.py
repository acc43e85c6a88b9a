import numpy as np

from navtuner_cli.nav.egocircle import EgoCircle
from navtuner_cli.nav.local_planner import GLOBAL_CLASS, LocalPlanner
from navtuner_cli.nav.synthetic import cylinder_scan
from navtuner_cli.params import Params
from navtuner_cli.spec import PlannerSpec, RobotSpec

FOV = np.deg2rad(60.0)
ANGLES = -0.5 * FOV + (np.arange(128) + 0.5) * (FOV / 128)
ALL = -np.pi + (np.arange(1024) + 0.5) * 2 * np.pi / 1024


def drive(obstacles, start, goal, params=Params(), timeout=40.0):
    """Closed loop: egocircle + local planner on a unicycle with acceleration limits."""
    robot = RobotSpec()
    eg, lp = EgoCircle(), LocalPlanner(PlannerSpec(), robot, params)
    pose, v, w, t = np.array(start, float), 0.0, 0.0, 0.0
    path = np.linspace(pose[:2], goal, 200)
    clearance, stops, dt = np.inf, 0, 0.02
    while t < timeout:
        eg.update(pose, cylinder_scan(pose, obstacles, ANGLES), ANGLES, 5.5)
        res = lp.plan(t, pose, np.array([v, w]), eg, path, goal)
        assert abs(res.v) <= robot.max_v + 1e-9 and abs(res.w) <= robot.max_w + 1e-9
        stops += not res.feasible
        for _ in range(10):  # 5 Hz commands, 50 Hz integration
            v += np.clip(res.v - v, -robot.acc_v * dt, robot.acc_v * dt)
            w += np.clip(res.w - w, -robot.acc_w * dt, robot.acc_w * dt)
            pose = pose + dt * np.array([v * np.cos(pose[2]), v * np.sin(pose[2]), w])
            for cx, cy, rad in obstacles:
                clearance = min(
                    clearance, np.hypot(pose[0] - cx, pose[1] - cy) - rad - robot.radius
                )
        t += 0.2
        if np.hypot(*(pose[:2] - goal)) < 0.1:
            return True, t, clearance, stops
    return False, t, clearance, stops


def test_closed_loop_reaches_a_goal_past_cylinders_without_contact():
    obstacles = [(2.0, 0.05, 0.15), (3.5, -0.6, 0.15), (3.6, 0.7, 0.15), (5.0, 0.1, 0.15)]
    ok, t, clearance, stops = drive(obstacles, (0.0, 0.0, 0.0), np.array([6.0, 0.0]))
    assert ok and clearance > 0.0 and stops == 0
    assert t < 25.0  # 6 m at <= 0.5 m/s plus detours


def test_closed_loop_through_a_random_field():
    rng = np.random.default_rng(3)
    obs = []
    while len(obs) < 12:
        x, y = rng.uniform(1.0, 5.0), rng.uniform(-1.5, 1.5)
        if all(np.hypot(x - a, y - b) > 1.0 for a, b, _ in obs):
            obs.append((x, y, 0.15))
    ok, _, clearance, _ = drive(obs, (0.0, 0.0, 0.0), np.array([6.0, 0.0]))
    assert ok and clearance > 0.0


def ego(obstacles, pose=np.zeros(3)):
    eg = EgoCircle()
    eg.update(pose, cylinder_scan(pose, obstacles, ALL), ALL, 5.5)
    return eg


def test_candidates_in_world_frame_start_at_the_robot():
    pose = np.array([2.0, -1.0, 0.7])
    goal = np.array([8.0, 3.0])
    lp = LocalPlanner(PlannerSpec(), RobotSpec(), Params())
    obs = [(pose[0] + 1.5 * np.cos(0.7), pose[1] + 1.5 * np.sin(0.7), 0.2)]
    res = lp.plan(0.0, pose, np.zeros(2), ego(obs, pose), np.linspace(pose[:2], goal, 50), goal)
    assert res.classes[0] == GLOBAL_CLASS and len(res.candidates) == len(res.costs)
    for c in res.candidates:
        assert c.shape[1] == 3 and np.allclose(c[0], pose)
        assert np.hypot(*(c[-1, :2] - pose[:2])) <= 3.0 + 1e-9
    # the global-plan band ends on the path, at the egocircle radius
    end = res.candidates[0][-1, :2]
    assert np.isclose(np.hypot(*(end - pose[:2])), 3.0)
    g, e = goal - pose[:2], end - pose[:2]
    assert abs(g[0] * e[1] - g[1] * e[0]) / np.hypot(*g) < 0.1  # on the straight path


def test_no_path_heads_for_the_goal():
    lp = LocalPlanner(PlannerSpec(), RobotSpec(), Params())
    res = lp.plan(0.0, np.zeros(3), np.zeros(2), ego([]), None, np.array([0.0, 2.0]))
    assert res.gaps == [] and len(res.candidates) == 1
    assert np.allclose(res.candidates[0][-1, :2], [0.0, 2.0])
    assert res.v >= 0 and res.w > 0  # goal on the left: turn left


def test_goal_reached_stops():
    lp = LocalPlanner(PlannerSpec(), RobotSpec(), Params())
    res = lp.plan(0.0, np.zeros(3), np.zeros(2), ego([]), None, np.array([0.05, 0.0]))
    assert res.feasible and res.v == 0.0 and res.w == 0.0 and res.selected == -1


def test_infeasible_stops_and_resets():
    wall = [(1.3, y, 0.1) for y in np.arange(-0.6, 0.61, 0.1)]
    goal = np.array([6.0, 0.0])
    path = np.linspace([0.0, 0.0], goal, 121)
    lp = LocalPlanner(PlannerSpec(), RobotSpec(), Params(selection_prefer_initial_plan=0.0))
    res = lp.plan(0.0, np.zeros(3), np.zeros(2), ego([(3.0, 2.0, 0.2)]), path, goal)
    assert res.feasible and lp._current == GLOBAL_CLASS
    lp.set_params(Params(selection_prefer_initial_plan=0.0, feasibility_check_no_poses=20))
    res = lp.plan(0.2, np.zeros(3), np.zeros(2), ego(wall), path, goal)
    assert not res.feasible and (res.v, res.w) == (0.0, 0.0) and res.reason.startswith("infeasible")
    assert lp._current is None and lp._classes == []


def test_gap_classes_persist_while_the_robot_moves():
    obs = [(2.0, 0.0, 0.3)]
    goal = np.array([6.0, 0.0])
    lp = LocalPlanner(PlannerSpec(), RobotSpec(), Params())
    p0, p1 = np.zeros(3), np.array([0.2, 0.05, 0.1])
    r0 = lp.plan(0.0, p0, np.zeros(2), ego(obs, p0), np.linspace([0, 0], goal, 60), goal)
    r1 = lp.plan(0.2, p1, np.zeros(2), ego(obs, p1), np.linspace(p1[:2], goal, 60), goal)
    assert r0.classes[r0.selected] == r1.classes[r1.selected]
    assert not r1.switched
    assert len(set(r1.classes[1:]) & set(r0.classes[1:])) >= len(r1.gaps) - 1


def test_set_params_takes_effect_next_cycle():
    lp = LocalPlanner(PlannerSpec(), RobotSpec(), Params())
    obs = [(1.2, 0.4, 0.15), (2.6, 1.4, 0.15), (3.9, -0.2, 0.15), (4.5, -2.0, 0.15)]
    goal, path = np.array([6.0, 0.0]), np.linspace([0, 0], [6.0, 0.0], 60)
    a = lp.plan(0.0, np.zeros(3), np.zeros(2), ego(obs), path, goal)
    lp.set_params(Params(max_depth=5.0))
    b = lp.plan(0.2, np.zeros(3), np.zeros(2), ego(obs), path, goal)
    assert lp.params.max_depth == 5.0
    assert max(len(c) for c in b.candidates) > max(len(c) for c in a.candidates)
