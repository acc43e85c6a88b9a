import numpy as np

from navtuner_cli.nav.egocircle import EgoCircle
from navtuner_cli.nav.synthetic import cylinder_scan as _scan

FOV = np.deg2rad(60.0)
ANGLES = -0.5 * FOV + (np.arange(128) + 0.5) * (FOV / 128)


def cylinder_scan(pose, obstacles, angles=ANGLES, range_max=5.5):
    return _scan(pose, obstacles, angles, range_max)


def bin_of(eg, angle):
    return int((angle + np.pi) / eg.bin_width)


def test_bin_layout():
    eg = EgoCircle()
    assert eg.bin_angles.shape == (512,)
    assert np.isclose(eg.bin_angles[0], -np.pi + np.pi / 512)
    assert np.allclose(np.diff(eg.bin_angles), 2 * np.pi / 512)


def test_obstacle_is_remembered_after_leaving_the_fov():
    eg = EgoCircle()
    obs = [(2.0, 0.0, 0.15)]
    pose = np.array([0.0, 0.0, 0.0])
    eg.update(pose, cylinder_scan(pose, obs), ANGLES, 5.5)
    assert np.isclose(eg.ranges(3.0)[bin_of(eg, 0.0)], 1.85, atol=0.01)
    # turn left by 90 deg: the cylinder is now outside the 60 deg FOV, at the robot's right
    pose = np.array([0.0, 0.0, 0.5 * np.pi])
    scan = cylinder_scan(pose, obs)
    assert np.all(scan > 5.5)  # the sensor no longer sees it
    eg.update(pose, scan, ANGLES, 5.5)
    r = eg.ranges(3.0)
    assert np.isclose(r[bin_of(eg, -0.5 * np.pi)], 1.85, atol=0.01)
    # nothing is left in front (the FOV saw free space)
    assert np.all(r[bin_of(eg, -0.5) : bin_of(eg, 0.5)] == 3.0)


def test_points_move_with_the_odometry():
    eg = EgoCircle()
    obs = [(2.0, 0.0, 0.15)]
    pose = np.array([0.0, 0.0, 0.0])
    eg.update(pose, cylinder_scan(pose, obs), ANGLES, 5.5)
    # drive 1 m forward blind (an empty scan from a sensor facing away)
    eg.update(np.array([1.0, 0.0, 0.0]), np.array([]), np.array([]), 5.5)
    assert np.isclose(eg.ranges(3.0).min(), 0.85, atol=0.01)
    pts = eg.points(3.0)
    assert np.all(np.abs(pts[:, 0] - 0.85) < 0.16)


def test_seen_through_points_are_cleared():
    eg = EgoCircle()
    pose = np.array([0.0, 0.0, 0.0])
    eg.update(pose, cylinder_scan(pose, [(2.0, 0.0, 0.15)]), ANGLES, 5.5)
    assert eg.ranges(5.5).min() < 2.0
    eg.update(pose, cylinder_scan(pose, []), ANGLES, 5.5)  # the obstacle went away
    assert np.all(eg.ranges(5.5) == 5.5)
    assert eg.points(5.5).shape == (0, 2)


def test_farther_return_clears_nearer_point_but_keeps_the_new_one():
    eg = EgoCircle()
    pose = np.array([0.0, 0.0, 0.0])
    eg.update(pose, cylinder_scan(pose, [(1.0, 0.0, 0.15)]), ANGLES, 5.5)
    eg.update(pose, cylinder_scan(pose, [(3.0, 0.0, 0.15)]), ANGLES, 5.5)
    assert np.isclose(eg.ranges(5.5)[bin_of(eg, 0.0)], 2.85, atol=0.01)


def test_radius_clips_at_query_time_and_observation_ignores_it():
    eg = EgoCircle()
    pose = np.array([0.0, 0.0, 0.0])
    eg.update(pose, cylinder_scan(pose, [(4.0, 0.0, 0.15)]), ANGLES, 5.5)
    b = bin_of(eg, 0.0)
    assert eg.ranges(3.0)[b] == 3.0 and len(eg.points(3.0)) == 0
    assert np.isclose(eg.ranges(5.0)[b], 3.85, atol=0.01) and len(eg.points(5.0)) > 0
    obs = eg.observation()
    assert obs.shape == (512,) and obs.min() >= 0 and obs.max() <= 1
    assert np.isclose(obs[b], 3.85 / 5.5, atol=0.01)
    assert obs[bin_of(eg, np.pi / 2)] == 1.0


def test_points_beyond_max_range_are_dropped():
    eg = EgoCircle()
    pose = np.array([0.0, 0.0, 0.0])
    eg.update(pose, cylinder_scan(pose, [(5.0, 0.0, 0.15)]), ANGLES, 5.5)
    assert len(eg.points(5.5)) > 0
    eg.update(np.array([-1.0, 0.0, 0.0]), np.array([]), np.array([]), 5.5)
    assert len(eg.points(10.0)) == 0


def test_reset_forgets():
    eg = EgoCircle()
    pose = np.array([0.0, 0.0, 0.0])
    eg.update(pose, cylinder_scan(pose, [(1.0, 0.0, 0.15)]), ANGLES, 5.5)
    eg.reset()
    assert eg.pose is None and np.all(eg.observation() == 1.0)
