"""The per-process world cache and the sweep's world order: the same episodes, faster."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from navtuner_cli.config import load_spec
from navtuner_cli.experiment import episode as ep
from navtuner_cli.experiment.episode import episode_world, run_episode, world_key
from navtuner_cli.experiment.sweep import world_order
from navtuner_cli.nav.reference import reference_path
from navtuner_cli.worlds.build import world_from_spec

SPEC = ["seed=11", "obstacles.fraction=0.5", "obstacles.rho=1.0", "episode.timeout=30"]


@pytest.fixture(autouse=True)
def empty_cache():
    ep._WORLDS.clear()
    yield
    ep._WORLDS.clear()


def _plain(result) -> dict:
    d = result.to_dict()
    d.pop("wall_time")
    d.pop("extra")
    return d


def test_the_cached_world_is_the_built_one_and_read_only():
    spec = load_spec(SPEC)
    setup = episode_world(spec)
    assert episode_world(spec) is setup
    assert setup.world.to_dict() == world_from_spec(spec).to_dict()
    grid = setup.world.occupancy(spec.world.resolution, obstacles=True)
    path, l_min = reference_path(grid, setup.world.start[:2], setup.world.goal, spec.robot.radius)
    np.testing.assert_array_equal(setup.ref_path, path)
    assert setup.l_min == l_min
    with pytest.raises(ValueError, match="read-only"):
        setup.world.walls[0, 0] = 1.0
    with pytest.raises(ValueError, match="read-only"):
        setup.ref_path[0, 0] = 1.0


def test_difficulty_is_computed_on_first_use_only():
    from navtuner_cli.experiment.episode import world_difficulty

    spec = load_spec(SPEC)
    setup = episode_world(spec)
    assert setup._difficulty is None  # a DQN rollout never pays for it
    assert setup.difficulty == world_difficulty(spec, world_from_spec(spec))
    assert setup.difficulty is setup.difficulty


def test_an_episode_on_a_cached_world_equals_one_on_a_fresh_world():
    spec = load_spec(SPEC)
    cold = run_episode(spec)
    assert world_key(spec) in ep._WORLDS
    warm = run_episode(spec)
    ep._WORLDS.clear()
    assert _plain(cold) == _plain(warm) == _plain(run_episode(spec))
    # Another tuner on the cached world: its own episode, the same world.
    other = run_episode(load_spec([*SPEC, "planner.max_depth=1.5"]))
    assert other.start == cold.start and other.goal == cold.goal
    assert other.difficulty == cold.difficulty


def test_the_key_follows_world_fields_only():
    base = load_spec(SPEC)
    assert world_key(base) == world_key(load_spec([*SPEC, "tuner=oracle"]))
    assert world_key(base) == world_key(load_spec([*SPEC, "planner.max_depth=1.5"]))
    for other in (["seed=12"], ["obstacles.rho=1.25"], ["world.layout=1"], ["robot.radius=0.2"]):
        assert world_key(base) != world_key(load_spec([*SPEC, *other]))


def test_the_cache_keeps_the_newest_worlds():
    for s in range(ep.WORLD_CACHE_SIZE + 3):
        episode_world(load_spec([f"seed={s}"]))
    assert len(ep._WORLDS) == ep.WORLD_CACHE_SIZE
    assert world_key(load_spec(["seed=0"])) not in ep._WORLDS
    assert world_key(load_spec([f"seed={ep.WORLD_CACHE_SIZE + 2}"])) in ep._WORLDS


@dataclasses.dataclass
class _Cell:
    spec: object
    name: str


def test_world_order_groups_by_world_in_first_appearance_order():
    specs = {s: load_spec([f"seed={s}"]) for s in (5, 6, 7)}
    tuned = {s: load_spec([f"seed={s}", "planner.max_depth=1.5"]) for s in (5, 6, 7)}
    cells = [
        _Cell(specs[6], "a6"), _Cell(specs[5], "a5"), _Cell(specs[7], "a7"),
        _Cell(tuned[6], "b6"), _Cell(tuned[5], "b5"), _Cell(tuned[7], "b7"),
        _Cell(specs[6], "c6"),
    ]  # fmt: skip
    assert [c.name for c in world_order(cells)] == ["a6", "b6", "c6", "a5", "b5", "a7", "b7"]
    assert world_order([]) == []
