"""The compiled planar ray caster against pybullet's ray test on the same worlds."""

import math

import numpy as np
import pytest
from sim_worlds import room

from navtuner_cli.config import load_runnable_spec
from navtuner_cli.errors import NavTunerError
from navtuner_cli.sim.raycast import RayCaster
from navtuner_cli.sim.simulator import Simulator
from navtuner_cli.spec import RobotSpec, SensorSpec
from navtuner_cli.worlds.base import Obstacle
from navtuner_cli.worlds.build import world_from_spec

GRAZE = 2e-3  # pybullet accepts hits this close outside a triangle's edge, at most


def _pair(world, sensor: SensorSpec):
    """(compiled, pybullet) simulators of one world and sensor."""
    a = Simulator(world, RobotSpec(), sensor)
    b = Simulator(world, RobotSpec(), SensorSpec(**{**sensor.__dict__, "raycast": "pybullet"}))
    return a, b


def _compare(world, sensor: SensorSpec, poses) -> tuple[int, int]:
    """(rays, rays that differ by more than 1e-9 m); every difference must be a ray
    that passes within GRAZE of a footprint corner, where pybullet's tolerance
    and exact geometry part."""
    a, b = _pair(world, sensor)
    corners = a._caster.verts
    rays = differ = 0
    try:
        for x, y, th in poses:
            for sim in (a, b):
                sim._x, sim._y, sim._th = x, y, th
            got, ref = a.scan(), b.scan()
            bad = np.flatnonzero(np.abs(got - ref) > 1e-9)
            rays += len(got)
            differ += len(bad)
            for k in bad:
                ang = th + a.scan_angles[k]
                near = []
                for r in (got[k], ref[k]):
                    if r <= sensor.range_max:
                        p = np.array([x + r * math.cos(ang), y + r * math.sin(ang)])
                        near.append(np.hypot(*(corners - p).T).min())
                assert near and min(near) < GRAZE, (x, y, th, k, got[k], ref[k], near)
    finally:
        a.close()
        b.close()
    return rays, differ


@pytest.mark.parametrize(
    "overrides",
    [
        ["world=maze", "obstacles.fraction=1.0"],
        ["world=maze", "obstacles=test_types", "obstacles.fraction=1.0", "world.layout=1"],
        ["world=office", "obstacles.fraction=0.5"],
        ["world=campus", "obstacles.fraction=1.0"],
        ["world=sector", "obstacles.fraction=1.0"],
    ],
)
def test_compiled_scans_equal_pybullet_away_from_corners(overrides):
    spec = load_runnable_spec([*overrides, "seed=3"])
    world = world_from_spec(spec)
    rng = np.random.default_rng(7)
    b = world.bounds
    poses = np.column_stack(
        [
            rng.uniform(b[0], b[2], 150),
            rng.uniform(b[1], b[3], 150),
            rng.uniform(-math.pi, math.pi, 150),
        ]
    )
    rays, differ = _compare(world, spec.sensor, poses)
    assert differ <= 1e-3 * rays


@pytest.mark.parametrize("fov, rays", [(360.0, 97), (359.0, 360), (120.0, 2), (60.0, 1)])
def test_any_fan_equals_pybullet(fov, rays):
    # Wide fans wrap around the heading, where the angular culling is easiest to get wrong.
    obs = [Obstacle("cylinder_r015", 1.0, 0.5, 0.3), Obstacle("box_030", -1.2, -0.4, 0.3)]
    obs += [Obstacle("cylinder_d010", -0.5 + 0.4 * i, 1.6, 0.1) for i in range(6)]
    rng = np.random.default_rng(1)
    poses = np.column_stack(
        [rng.uniform(-2.5, 2.5, 80), rng.uniform(-2.5, 2.5, 80), rng.uniform(-4, 4, 80)]
    )
    rays_, differ = _compare(room(obs), SensorSpec(fov_deg=fov, rays=rays), poses)
    assert differ <= 1e-3 * rays_


def test_from_inside_a_solid_the_ray_meets_its_far_side():
    # As pybullet's ray test does (it reports back faces): the box spans x in [1.85, 2.15].
    world = room([Obstacle("box_030", 2.0, 0.0, 0.3)])
    a, b = _pair(world, SensorSpec(rays=5, fov_deg=1.0))
    try:
        for sim in (a, b):
            sim._x, sim._y, sim._th = 2.0, 0.0, 0.0
        np.testing.assert_allclose(a.scan(), 0.15 / np.cos(a.scan_angles), atol=1e-9)
        np.testing.assert_allclose(a.scan(), b.scan(), atol=1e-9)
    finally:
        a.close()
        b.close()


def test_known_distances():
    # Unit square at x in [2, 3], rays straight ahead and 45 degrees up.
    caster = RayCaster(np.array([[2.0, -0.5, 3.0, 0.5]]), [], np.array([0.0, math.pi / 4]))
    t = caster.cast(0.0, 0.0, 0.0, 5.0)
    assert t[0] == pytest.approx(2.0, abs=1e-12)
    assert t[1] == -1.0  # passes above the square's corner (2, 0.5)
    # Beyond the length: no hit; from behind (heading pi): none either.
    assert caster.cast(0.0, 0.0, 0.0, 1.9)[0] == -1.0
    assert caster.cast(0.0, 0.0, math.pi, 5.0)[0] == -1.0
    # An empty world has nothing to meet.
    assert np.all(RayCaster(None, [], np.array([0.0, 0.1])).cast(0, 0, 0, 5.0) == -1.0)


def test_an_uneven_fan_is_refused():
    with pytest.raises(ValueError, match="evenly"):
        RayCaster(None, [], np.array([0.0, 0.1, 0.3]))


def test_unknown_backend_is_a_user_error():
    with pytest.raises(NavTunerError, match="sensor.raycast"):
        Simulator(room(), RobotSpec(), SensorSpec(raycast="optix"))
