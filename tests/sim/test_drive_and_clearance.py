"""Exact equivalence of the simulator's fast paths with what they replaced: the
squared distance transform against scipy's, the clearance bound against the
scipy-based construction, and `Simulator.drive` against one `step` at a time
with the episode loop's per-step path length and goal check."""

import math

import numpy as np
import pytest
from scipy.ndimage import distance_transform_edt
from sim_worlds import room

from navtuner_cli.sim.geometry import (
    _FAR,
    ClearanceMap,
    _squared_edt,
    as_rects,
    obstacle_footprint,
)
from navtuner_cli.sim.simulator import Simulator
from navtuner_cli.spec import RobotSpec, SensorSpec
from navtuner_cli.worlds.base import Obstacle

# ------------------------------------------------------------------ distance transform


def _scipy_squared(solid):
    """Squared cell distance to the nearest solid cell, from scipy's feature transform."""
    iy, ix = distance_transform_edt(~solid, return_distances=False, return_indices=True)
    gy, gx = np.indices(solid.shape)
    return ((iy - gy) ** 2 + (ix - gx) ** 2).astype(np.float64)


def test_squared_edt_equals_scipy_on_random_grids():
    rng = np.random.default_rng(1)
    n = 0
    for shape in [(1, 1), (1, 30), (30, 1), (2, 3), (45, 61), (128, 97)]:
        for density in (0.001, 0.01, 0.1, 0.5, 0.95):
            solid = rng.random(shape) < density
            if not solid.any():
                solid[rng.integers(shape[0]), rng.integers(shape[1])] = True
            got = _squared_edt(solid)
            assert got.dtype == np.float64 and got.shape == shape
            np.testing.assert_array_equal(got, _scipy_squared(solid))
            # What ClearanceMap uses: the square root, as scipy's distances.
            np.testing.assert_array_equal(np.sqrt(got), distance_transform_edt(~solid))
            n += 1
    # A single corner cell: the largest distances, along the far corner.
    solid = np.zeros((200, 150), dtype=bool)
    solid[0, 0] = True
    got = _squared_edt(solid)
    np.testing.assert_array_equal(got, _scipy_squared(solid))
    assert got[199, 149] == 199**2 + 149**2
    assert n == 30


def test_squared_edt_equals_scipy_on_many_small_grids():
    # Small grids with few solid cells: many ties between parabola breakpoints.
    rng = np.random.default_rng(7)
    for _ in range(600):
        shape = tuple(int(v) for v in rng.integers(1, 24, size=2))
        solid = rng.random(shape) < rng.choice([0.02, 0.05, 0.1, 0.3])
        if not solid.any():
            solid[rng.integers(shape[0]), rng.integers(shape[1])] = True
        np.testing.assert_array_equal(_squared_edt(solid), _scipy_squared(solid))


def test_squared_edt_all_free_and_all_solid():
    assert np.all(_squared_edt(np.zeros((7, 9), dtype=bool)) >= _FAR)
    np.testing.assert_array_equal(_squared_edt(np.ones((7, 9), dtype=bool)), np.zeros((7, 9)))
    one = np.zeros((7, 9), dtype=bool)
    one[3, 4] = True
    np.testing.assert_array_equal(_squared_edt(one), _scipy_squared(one))


# ------------------------------------------------------------------ clearance bound


def _scipy_clearance(rects, obstacles, bounds, res=0.05, margin=1.0, tol=0.01):
    """(solid, bound) of ClearanceMap as built with numpy disc marking and scipy's EDT."""
    x0, y0 = bounds[0] - margin, bounds[1] - margin
    nx = int(math.ceil((bounds[2] + margin - x0) / res))
    ny = int(math.ceil((bounds[3] + margin - y0) / res))
    solid = np.zeros((ny, nx), dtype=bool)
    inv = 1.0 / res

    def span(lo, hi, org, n):
        return max(int(math.floor((lo - org) * inv)), 0), min(
            int(math.floor((hi - org) * inv)) + 1, n
        )

    pad = 1e-9
    for r in as_rects(rects):
        i0, i1 = span(r[0] - pad, r[2] + pad, x0, nx)
        j0, j1 = span(r[1] - pad, r[3] + pad, y0, ny)
        solid[j0:j1, i0:i1] = True
    for ob in obstacles:
        kind, g = obstacle_footprint(ob, tol)
        if kind == "rect":
            i0, i1 = span(g[0] - pad, g[2] + pad, x0, nx)
            j0, j1 = span(g[1] - pad, g[3] + pad, y0, ny)
            solid[j0:j1, i0:i1] = True
            continue
        cx, cy, rr = g[0], g[1], g[2] + pad
        i0, i1 = span(cx - rr, cx + rr, x0, nx)
        j0, j1 = span(cy - rr, cy + rr, y0, ny)
        if i0 >= i1 or j0 >= j1:
            continue
        cx0 = x0 + np.arange(i0, i1) * res
        cy0 = y0 + np.arange(j0, j1) * res
        dx = np.maximum(np.maximum(cx0 - cx, cx - (cx0 + res)), 0.0)
        dy = np.maximum(np.maximum(cy0 - cy, cy - (cy0 + res)), 0.0)
        solid[j0:j1, i0:i1] |= dy[:, None] ** 2 + dx[None, :] ** 2 <= rr * rr
    if solid.any():
        edt = distance_transform_edt(~solid) * res
        bound = np.where(solid, 0.0, edt - math.sqrt(2.0) * res)
    else:
        bound = np.full(solid.shape, np.inf)
    return solid, np.maximum(bound, 0.0)


def _obstacles(rng, n_cyl, n_box, lo=-4.0, hi=4.0):
    obs = [Obstacle("cylinder_r015", *rng.uniform(lo, hi, 2), 0.3) for _ in range(n_cyl)]
    obs += [Obstacle("cylinder_d010", *rng.uniform(lo, hi, 2), 0.1) for _ in range(n_cyl // 2)]
    obs += [Obstacle("box_015", *rng.uniform(lo, hi, 2), 0.15) for _ in range(n_box)]
    return obs


@pytest.mark.parametrize(
    "case",
    ["walls_and_obstacles", "cylinders_only", "off_map_cylinders", "off_map_boxes", "walls_only",
     "empty"],
)  # fmt: skip
def test_clearance_map_equals_scipy_construction(case):
    rng = np.random.default_rng(sum(map(ord, case)))  # fixed per case
    bounds = (-5.0, -5.0, 5.0, 4.3)
    rects = np.array([[-5, -5, 5, -4.8], [-1.03, 0.31, 2.17, 0.77], [4.9, -5, 5, 4.3]])
    obs = {
        "walls_and_obstacles": _obstacles(rng, 20, 10),
        "cylinders_only": _obstacles(rng, 30, 0, -6.2, 6.2),  # some past the margin
        "off_map_cylinders": [
            Obstacle("cylinder_r015", 30.0, 0.0, 0.3),
            Obstacle("cylinder_r015", 0.0, -6.1, 0.3),
        ],  # fmt: skip
        "off_map_boxes": [
            Obstacle("box_030", 0.0, -6.4, 0.3),
            Obstacle("box_015", -6.3, 1.0, 0.15),
            Obstacle("box_030", 30.0, 0.0, 0.3),
            *_obstacles(rng, 0, 8, -6.5, 6.5),
        ],  # fmt: skip
        "walls_only": [],
        "empty": [],
    }[case]
    if case in ("cylinders_only", "off_map_cylinders", "empty"):
        rects = np.zeros((0, 4))
    cm = ClearanceMap(rects, obs, bounds, resolution=0.05)
    solid, bound = _scipy_clearance(rects, obs, bounds, res=0.05)
    np.testing.assert_array_equal(cm.solid, solid)
    np.testing.assert_array_equal(cm.bound, bound)
    if case == "empty":
        assert np.all(cm.bound == np.inf)
    else:
        assert solid.any() and np.isfinite(bound).all()
    # `at` reads the bound of the point's cell (rows converted lazily), 0 off the map.
    ny, nx = bound.shape
    x0, y0 = cm.origin
    px = rng.uniform(x0 - 0.5, x0 + nx * 0.05 + 0.5, 3000)
    py = rng.uniform(y0 - 0.5, y0 + ny * 0.05 + 0.5, 3000)
    for x, y in zip(px, py, strict=True):
        ix, iy = int((x - x0) * 20.0), int((y - y0) * 20.0)
        want = bound[iy, ix] if (0 <= ix < nx and 0 <= iy < ny and x >= x0 and y >= y0) else 0.0
        assert cm.at(x, y) == want
    assert cm.at(x0 + 0.01, y0 + 0.01) == bound[0, 0]
    assert cm.at(x0 - 1e-12, y0 + 0.01) == 0.0


# ------------------------------------------------------------------ drive


def _stepwise_cycle(sim, v, w, n, goal, tol):
    """The episode loop before `drive`: one step at a time, length and goal checked."""
    steps, outcome = [], ""
    for _ in range(n):
        prev = sim.pose[:2].copy()
        collided = sim.step(v, w, 1)
        xy = sim.pose[:2]
        steps.append(float(np.hypot(*(xy - prev))))
        if collided:
            outcome = "collision"
            break
        if np.hypot(*(xy - goal)) <= tol:
            outcome = "success"
            break
    return outcome, steps


def _state(sim):
    return (
        sim.pose.tolist(),
        sim.velocity.tolist(),
        sim.time,
        sim.collided,
        sim._v,
        sim._w,
        sim._travel,
        sim._safe_travel,
        sim.contact_queries,
    )


@pytest.fixture(scope="module")
def sims():
    world = room([Obstacle("box_030", 2.0, 0.0, 0.3), Obstacle("cylinder_r015", -1.0, 1.5, 0.3)])
    a = Simulator(world, RobotSpec(), SensorSpec(rays=8))
    b = Simulator(world, RobotSpec(), SensorSpec(rays=8))
    yield a, b
    a.close()
    b.close()


def _run_both(sims, pose, commands, goal, tol):
    """Drive `a` and step `b` through the same cycles; every cycle must agree exactly."""
    a, b = sims
    a.reset(pose)
    b.reset(pose)
    goal = np.asarray(goal, dtype=float)
    results = []
    for v, w, n in commands:
        got = a.drive(v, w, n, goal, tol)
        want = _stepwise_cycle(b, v, w, n, goal, tol)
        assert got[0] == want[0]
        assert got[1] == want[1]  # per-step lengths, bit for bit
        assert _state(a) == _state(b)
        results.append(got)
        if got[0]:
            break
    return results


def test_drive_equals_steps_on_a_random_walk(sims):
    rng = np.random.default_rng(12)
    commands = [(float(rng.uniform(-0.2, 0.6)), float(rng.uniform(-1.5, 1.5)), 10)
                for _ in range(60)]  # fmt: skip
    commands[5] = (0.3, 0.0, 10)  # straight: the w = 0 branch
    commands[6] = (0.0, 0.0, 7)  # braking to rest
    res = _run_both(sims, (-1.5, -1.5, 0.3), commands, (50.0, 50.0), 0.1)
    total = sum(sum(s) for _, s in res)
    assert total > 1.0


def test_drive_reaches_the_goal_mid_cycle(sims):
    # Straight along +x from rest: the robot is 0.124 m along after 25 steps (0.116
    # after 24), so the goal is within tol on the 5th step of the third 10-step cycle.
    res = _run_both(sims, (-2.0, -2.0, 0.0), [(0.4, 0.0, 10)] * 6, (-1.78, -2.0), 0.1)
    assert [r[0] for r in res] == ["", "", "success"]
    assert len(res[-1][1]) == 5


def test_drive_goal_check_is_exact_at_the_tolerance(sims):
    """A goal exactly `tol` away at some step succeeds there; a hair less does not."""
    a, b = sims
    pose, cmd = (-2.0, 2.0, -0.4), (0.35, 0.6, 10)
    b.reset(pose)
    goal = np.array([-1.0, 1.5])
    dists = []
    for _ in range(25):
        b.step(*cmd[:2], 1)
        dists.append(float(np.hypot(*(b.pose[:2] - goal))))
    k = int(np.argmin(dists[:18]))
    tol = min(dists[: k + 1])
    assert dists.index(tol) == k and k % 10 not in (0, 9)
    res = _run_both(sims, pose, [cmd] * 3, goal, tol)
    assert res[-1][0] == "success" and sum(len(s) for _, s in res) == k + 1
    res = _run_both(sims, pose, [cmd] * 3, goal, np.nextafter(tol, 0.0))
    assert sum(len(s) for _, s in res) != k + 1


def test_drive_goal_check_uses_numpy_hypot(sims):
    """Where math.hypot and numpy's hypot differ by an ulp at the goal tolerance, the
    outcome follows numpy's, as the step loop's did."""
    a, b = sims
    pose, cmd, k = (-2.0, -1.0, 0.2), (0.4, 0.0, 10), 14
    b.reset(pose)
    xy = []
    for _ in range(k + 1):
        b.step(*cmd[:2], 1)
        xy.append(b.pose[:2].copy())
    rng = np.random.default_rng(3)
    heading = np.array([math.cos(0.2), math.sin(0.2)])
    for _ in range(20000):  # about 1 in 170 points differ
        goal = xy[k] + 0.3 * heading + rng.uniform(-0.05, 0.05, 2)
        dx, dy = xy[k] - goal
        d_np, d_math = float(np.hypot(dx, dy)), math.hypot(dx, dy)
        if d_np != d_math:
            break
    assert d_np != d_math
    # The tolerance at which the two disagree about step k.
    tol = d_np if d_math > d_np else float(np.nextafter(d_np, 0.0))
    assert all(np.hypot(*(p - goal)) > tol for p in xy[:k])
    res = _run_both(sims, pose, [cmd] * 3, goal, tol)
    n_steps = sum(len(s) for _, s in res)
    assert (n_steps == k + 1) == (d_np <= tol)


def test_drive_collides_mid_cycle(sims):
    # Box near face at x = 1.85: the robot (r = 0.177) touches it near x = 1.673.
    res = _run_both(sims, (0.53, 0.0, 0.0), [(0.5, 0.0, 10)] * 20, (50.0, 50.0), 0.1)
    assert res[-1][0] == "collision" and 0 < len(res[-1][1]) < 10
    a, _ = sims
    assert a.collided and 1.6 < a.pose[0] < 1.7
    # A collided robot stays put: no further steps (the step loop adds one zero length).
    before = _state(a)
    assert a.drive(0.5, 0.0, 10, np.array([50.0, 50.0]), 0.1) == ("collision", [])
    assert _state(a) == before


def test_drive_equals_steps_in_dynamic_mode():
    world = room(half=4.0)
    a, b, c = (Simulator(world, RobotSpec(mode="dynamic"), SensorSpec(rays=8)) for _ in range(3))
    try:
        pose, cmds = (-1.0, -1.0, 0.0), [(0.3, 0.4, 10), (0.4, -0.2, 10)] * 3
        c.reset(pose)
        for v, w, n in cmds[:3]:
            c.step(v, w, n)
        c.step(*cmds[3][:2], 4)
        goal = c.pose[:2]  # where the robot is after 34 steps: reached on the 4th of cycle 4
        res = _run_both((a, b), pose, cmds, goal, 1e-3)
        assert [r[0] for r in res] == ["", "", "", "success"] and len(res[-1][1]) == 4
    finally:
        for sim in (a, b, c):
            sim.close()
