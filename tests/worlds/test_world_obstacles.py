"""Obstacle placement: spacing, counts, shortfalls, validation, clearance."""

import numpy as np
import pytest

from navtuner_cli.errors import NavTunerError
from navtuner_cli.spec import ObstacleSpec, WorldSpec
from navtuner_cli.worlds.build import build_world
from navtuner_cli.worlds.obstacles import region_index


def _xy(w):
    return np.array([[o.x, o.y] for o in w.obstacles]).reshape(-1, 2)


def _pair_dist(xy):
    d = np.hypot(xy[:, None, 0] - xy[None, :, 0], xy[:, None, 1] - xy[None, :, 1])
    np.fill_diagonal(d, np.inf)
    return d


@pytest.mark.parametrize("rho", [0.75, 1.0, 1.25, 1.5])
def test_uniform_spacing_respects_rho(rho):
    w = build_world(WorldSpec(), ObstacleSpec(count=200, rho=rho), seed=5)
    assert w.placed == len(w.obstacles) > 50
    assert _pair_dist(_xy(w)).min() >= rho


def test_exact_count_where_it_fits_and_honest_count_where_not():
    fits = build_world(WorldSpec(), ObstacleSpec(count=200, rho=0.75), seed=2)
    assert fits.requested == fits.placed == 200
    tight = build_world(WorldSpec(), ObstacleSpec(count=200, rho=1.5), seed=2)
    assert tight.requested == 200
    assert 50 < tight.placed < 200 and tight.placed == len(tight.obstacles)


def test_fraction_is_of_the_world_maximum():
    w = build_world(WorldSpec(), ObstacleSpec(fraction=0.25, rho=0.75), seed=0)
    assert w.requested == 50 and w.placed == 50


def test_strict_shortfall_is_a_one_line_error_with_the_count():
    with pytest.raises(NavTunerError, match=r"only \d+ of 200 obstacles fit") as exc:
        build_world(WorldSpec(), ObstacleSpec(count=200, rho=1.5, strict=True), seed=2)
    assert "\n" not in str(exc.value)
    placed = build_world(WorldSpec(), ObstacleSpec(count=200, rho=1.5), seed=2).placed
    assert f"only {placed} of 200" in str(exc.value)


def test_nonuniform_spacing_per_region_and_min_rule_across():
    w = build_world(WorldSpec(), ObstacleSpec(count=200, placement="nonuniform"), seed=4)
    xy = _xy(w)
    reg = region_index(xy[:, 0], xy[:, 1], w.region_area, w.rho_regions.shape)
    assert (reg >= 0).all()
    rho = w.rho_regions.ravel()[reg]
    need = np.minimum(rho[:, None], rho[None, :])
    assert (_pair_dist(xy) >= need - 1e-12).all()
    # Several rho values in play, and each region's density query returns its rho.
    assert len(np.unique(w.rho_regions)) > 1
    assert np.array_equal(w.density_at(xy[:, 0], xy[:, 1]), rho)
    # Per-region quotas: round(200 / 25) = 8 each; dense regions fill up.
    quota = np.array(w.meta["quota"])
    assert quota.sum() == 200 and (quota == 8).all()
    placed = np.array(w.meta["placed_per_region"])
    assert placed.sum() == w.placed
    assert (placed[w.rho_regions == 0.75] == 8).all()


def test_obstacles_clear_walls_start_and_goal():
    w = build_world(
        WorldSpec(),
        ObstacleSpec(count=200, rho=0.75, types=["box_030", "cylinder_d030", "cylinder_d010"]),
        seed=6,
    )
    walls = w.walls
    for o in w.obstacles:
        h = o.size / 2
        dx = np.maximum(np.maximum(walls[:, 0] - o.x, o.x - walls[:, 2]), 0)
        dy = np.maximum(np.maximum(walls[:, 1] - o.y, o.y - walls[:, 3]), 0)
        if o.shape == "box":
            assert ((dx >= h) | (dy >= h)).all()
        else:
            assert (np.hypot(dx, dy) >= h).all()
        for p in (w.start[:2], w.goal):
            assert np.hypot(o.x - p[0], o.y - p[1]) >= 0.5 + o.radius
    assert {o.type for o in w.obstacles} == {"box_030", "cylinder_d030", "cylinder_d010"}
    sizes = {o.type: o.size for o in w.obstacles}
    assert sizes == {"box_030": 0.3, "cylinder_d030": 0.3, "cylinder_d010": 0.1}


@pytest.mark.parametrize(
    "kwargs, match",
    [
        ({"rho": 0.5}, "obstacles.rho"),
        ({"count": -1}, "obstacles.count"),
        ({"fraction": 1.5}, "obstacles.fraction"),
        ({"fraction": -0.1}, "obstacles.fraction"),
        ({"types": ["barrel"]}, "unknown obstacle type 'barrel'"),
        ({"types": []}, "obstacles.types"),
        ({"placement": "clustered"}, "obstacles.placement"),
    ],
)
def test_bad_obstacle_values_are_user_errors(kwargs, match):
    with pytest.raises(NavTunerError, match=match):
        build_world(WorldSpec(), ObstacleSpec(**kwargs), seed=0)
