"""`world=barn`: the world built from the BARN data, its config defaults and presets."""

from __future__ import annotations

import math

import numpy as np
import pytest

from navtuner_cli.config import load_spec
from navtuner_cli.errors import NavTunerError
from navtuner_cli.spec import ObstacleSpec, WorldSpec
from navtuner_cli.worlds import barn
from navtuner_cli.worlds.build import build_world, world_from_spec


def _barn(index=0, seed=400000, **kw) -> WorldSpec:
    return WorldSpec(name="barn", index=index, data=barn.DATA_FILE, max_obstacles=0, **kw)


def test_the_world_holds_the_data_cylinders_start_goal_and_path():
    w = build_world(_barn(0), ObstacleSpec(), seed=400000)
    data = barn.load_world(barn.DATA_FILE, 0)
    assert w.index == 0 and w.placed == w.requested == 209 == len(w.obstacles)
    assert {o.type for o in w.obstacles} == {"cylinder_d015"}
    assert all(o.radius == 0.075 for o in w.obstacles)
    np.testing.assert_array_equal([[o.x, o.y] for o in w.obstacles], data.cylinders)
    assert w.start == (-2.25, 3.0, 1.57) and w.goal == (-2.25, 13.0)  # no jitter asked
    np.testing.assert_array_equal(w.reference, data.path)
    assert barn.path_length(w.reference) == pytest.approx(13.5923, abs=1e-4)


def test_the_known_map_is_empty_and_the_true_map_holds_the_cylinders():
    w = build_world(_barn(0), ObstacleSpec(), seed=1)
    assert len(w.walls) == 0
    assert not w.occupancy(0.05, obstacles=False).data.any()  # what the planner starts from
    true = w.occupancy(0.05, obstacles=True)
    iy, ix = true.world_to_cell(-0.075, 0.075)  # the start box's corner cylinder
    assert true.data[iy, ix]


def test_the_jitter_is_drawn_from_the_seed_and_stays_small():
    spec = _barn(6, start_jitter=0.05, yaw_jitter=3.0)
    starts = [build_world(spec, ObstacleSpec(), seed=s).start for s in range(400000, 400010)]
    assert len(set(starts)) == 10  # the ten runs of a world start apart
    assert starts[0] == build_world(spec, ObstacleSpec(), seed=400000).start  # and repeat
    for x, y, yaw in starts:
        assert abs(x + 2.25) <= 0.05 and abs(y - 3.0) <= 0.05
        assert abs(yaw - 1.57) <= math.radians(3.0)
    other = build_world(_barn(12, start_jitter=0.05, yaw_jitter=3.0), ObstacleSpec(), seed=400000)
    assert other.start != starts[0]  # a seed jitters each world its own way


def test_a_bad_index_random_obstacles_and_a_huge_jitter_are_one_line_errors():
    with pytest.raises(NavTunerError, match=r"world.index must be in 0..299"):
        build_world(_barn(300), ObstacleSpec(), seed=0)
    with pytest.raises(NavTunerError, match="holds its own obstacles"):
        build_world(_barn(0), ObstacleSpec(count=5), seed=0)
    refused = 0
    for seed in range(10):  # +-3 m: some starts leave the box (2.2 m to either side)
        try:
            x, y, _ = build_world(_barn(0, start_jitter=3.0), ObstacleSpec(), seed=seed).start
        except NavTunerError as exc:
            assert "leaves BARN's start box or touches a cylinder" in str(exc)
            refused += 1
        else:
            assert -4.425 + 0.075 + 0.177 < x < -0.075 - 0.075 - 0.177 and 0.075 < y < 5.0
    assert 0 < refused < 10


def test_the_preset_sets_barn_run_rules_as_defaults_that_overrides_beat():
    spec = load_spec(["world=barn", "world.index=42"])
    assert spec.world.name == "barn" and spec.world.index == 42
    assert spec.planner.goal_tolerance == barn.GOAL_RADIUS == 1.0
    assert spec.episode.timeout == barn.TIME_LIMIT == 100.0
    assert spec.episode.clock_start_distance == barn.CLOCK_START_DISTANCE == 0.1
    assert (spec.world.start_jitter, spec.world.yaw_jitter) == (0.05, 3.0)
    spec = load_spec(["world=barn", "episode.timeout=60", "planner.goal_tolerance=0.5"])
    assert spec.episode.timeout == 60.0 and spec.planner.goal_tolerance == 0.5
    # other worlds keep their own rules, and their episode keys (see test_episode_key)
    maze = load_spec([])
    assert maze.episode.timeout == 300.0 and maze.planner.goal_tolerance == 0.1
    assert maze.episode.clock_start_distance == 0.0 and maze.world.index == 0


def test_world_from_spec_builds_the_composed_world():
    w = world_from_spec(load_spec(["world=barn", "world.index=250", "seed=7"]))
    assert w.index == 250 and w.placed == 365
