"""The BARN-like robot and sensor groups: a Jackal-sized disc and a 270 deg planar
lidar; the study's Turtlebot and depth camera stay the default."""

from __future__ import annotations

import math

import numpy as np
import pytest

from navtuner_cli.config import load_spec
from navtuner_cli.worlds.build import world_from_spec


def test_the_barn_like_robot_and_lidar_groups():
    spec = load_spec(["world=barn", "robot=jackal", "sensor=lidar270"])
    assert spec.robot.radius == 0.33 and spec.robot.mode == "kinematic"
    assert spec.robot.max_v == 0.5  # the stack's limits stay
    # TEB's obstacle distance keeps the Turtlebot's margin beyond the radius
    default = load_spec([])
    margin = default.planner.min_obstacle_dist - default.robot.radius
    assert spec.planner.min_obstacle_dist == pytest.approx(0.33 + margin, abs=1e-9)
    assert (
        load_spec(["robot=jackal", "planner.min_obstacle_dist=0.5"]).planner.min_obstacle_dist
        == 0.5
    )
    assert (spec.sensor.fov_deg, spec.sensor.rays, spec.sensor.range_max) == (270.0, 720, 30.0)
    assert default.robot.radius == 0.177 and default.sensor.fov_deg == 60.0


def test_the_lidar_scan_sees_all_round_but_behind():
    from navtuner_cli.sim.simulator import Simulator

    spec = load_spec(["world=barn", "sensor=lidar270", "seed=400000"])
    sim = Simulator(world_from_spec(spec), spec.robot, spec.sensor)
    try:
        a = sim.scan_angles
        assert len(a) == 720
        assert a[0] == pytest.approx(-math.radians(135) + math.radians(270) / 1440)
        assert a[-1] == pytest.approx(math.radians(135) - math.radians(270) / 1440)
        r = sim.scan()
        # the side walls of the start box, 2.2 m left and right of the start, minus
        # the cylinder radius; the beams at +-90 deg hit them
        side = [int(np.argmin(np.abs(a - s * math.pi / 2))) for s in (-1, 1)]
        for k in side:
            assert 2.0 < r[k] < 2.3
    finally:
        sim.close()


def test_the_jackal_disc_collides_where_the_turtlebot_passes():
    from navtuner_cli.sim.simulator import Simulator

    # 0.25 m from the start box's left column (centres at x = -4.425, r = 0.075):
    # clear for a 0.177 m disc, inside a 0.33 m one
    for robot, touches in (("kinematic", False), ("jackal", True)):
        spec = load_spec(["world=barn", f"robot={robot}", "world.start_jitter=0",
                          "world.yaw_jitter=0"])  # fmt: skip
        sim = Simulator(world_from_spec(spec), spec.robot, spec.sensor)
        try:
            sim.reset((-4.425 + 0.075 + 0.25, 3.0, math.pi / 2))
            assert sim.step(0.0, 0.0, 1) is touches
        finally:
            sim.close()
