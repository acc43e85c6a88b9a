"""A start-pose jitter in every world: the same problem under a tiny perturbation
(what a noise floor of outcomes is measured with). Nothing else of the world moves,
jitter 0 is the world as before, and the episode key of a spec without it is
unchanged."""

from __future__ import annotations

import numpy as np
import pytest

from navtuner_cli.config import load_spec
from navtuner_cli.errors import NavTunerError
from navtuner_cli.worlds.build import world_from_spec

CASES = [["world=maze", "obstacles.fraction=1.0", "obstacles.rho=1.0"],
         ["world=campus", "obstacles.fraction=0.5"]]  # fmt: skip


@pytest.mark.parametrize("ovs", CASES, ids=["maze", "campus"])
def test_a_jitter_moves_only_the_start_and_by_at_most_its_size(ovs):
    base = world_from_spec(load_spec([*ovs, "seed=7"]))
    moved = world_from_spec(load_spec([*ovs, "seed=7", "world.start_jitter=0.0001",
                                       "world.yaw_jitter=0.01"]))  # fmt: skip
    assert moved.start != base.start
    assert np.all(np.abs(np.subtract(moved.start[:2], base.start[:2])) <= 1e-4)
    assert abs(moved.start[2] - base.start[2]) <= np.radians(0.01) + 1e-12
    assert moved.goal == base.goal and moved.obstacles == base.obstacles
    other = world_from_spec(load_spec([*ovs, "seed=8", "world.start_jitter=0.0001"]))
    again = world_from_spec(load_spec([*ovs, "seed=7", "world.start_jitter=0.0001",
                                       "world.yaw_jitter=0.01"]))  # fmt: skip
    assert again.start == moved.start  # drawn from the seed: the same again
    assert other.start[:2] != base.start[:2]


def test_no_jitter_is_the_world_and_the_key_as_before():
    plain = load_spec(["world=maze", "seed=3"])
    zero = load_spec(["world=maze", "seed=3", "world.start_jitter=0.0"])
    assert plain.key() == zero.key()
    assert world_from_spec(plain).start == world_from_spec(zero).start
    assert load_spec(["world=maze", "seed=3", "world.start_jitter=0.001"]).key() != plain.key()


def test_a_jitter_off_the_free_space_is_one_line():
    with pytest.raises(NavTunerError, match="lower world.start_jitter"):
        world_from_spec(load_spec(["world=maze", "seed=3", "world.start_jitter=50"]))
