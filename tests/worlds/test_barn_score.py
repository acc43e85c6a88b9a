"""BARN's per-run score, success * OT / clip(AT, 2 OT, 8 OT), OT = path length / 2 m/s."""

from __future__ import annotations

import pytest

from navtuner_cli.worlds import barn


@pytest.mark.parametrize(
    "success, length, at, expected",
    [
        (True, 10.0, 5.0, 0.5),  # faster than 2 OT (OT = 5 s): the 0.5 cap
        (True, 10.0, 10.0, 0.5),  # exactly 2 OT
        (True, 10.0, 20.0, 0.25),  # 4 OT: a Turtlebot at 0.5 m/s on the reference path
        (True, 10.0, 39.9, 5.0 / 39.9),  # just inside 8 OT
        (True, 10.0, 40.0, 0.125),  # 8 OT
        (True, 10.0, 95.0, 0.125),  # slower still: the 0.125 floor
        (True, 12.0, 30.0, 6.0 / 30.0),
        (False, 10.0, 5.0, 0.0),  # a failure scores 0 however fast
        (False, 10.0, 100.0, 0.0),
    ],
)
def test_score_by_hand(success, length, at, expected):
    assert barn.score(success, length, at) == pytest.approx(expected, rel=1e-12)


def test_score_of_a_world_0_run():
    # world 0's reference path is 13.5923 m: OT = 6.79615 s; a success in AT = 21.0 s
    length = barn.load_world(barn.DATA_FILE, 0).path_length
    assert barn.optimal_time(length) == pytest.approx(6.79615, abs=1e-5)
    assert barn.score(True, length, 21.0) == pytest.approx(6.79615 / 21.0, abs=1e-6)


def test_score_needs_a_positive_optimal_time_and_a_finite_time():
    with pytest.raises(ValueError):
        barn.score(True, 0.0, 10.0)
    with pytest.raises(ValueError):
        barn.score(True, 10.0, float("nan"))


def test_the_mapping_and_length_of_a_path():
    xy = barn.cells_to_xy([[0, 0], [29, 29]])
    assert xy.ravel().tolist() == pytest.approx([-4.575, 5.075, -0.225, 9.425], abs=1e-12)
    assert barn.path_length([[0, 0], [3, 4], [3, 5]]) == 6.0
    assert barn.path_length([[1, 1]]) == 0.0


def test_the_best_score_a_robot_of_some_top_speed_can_reach():
    # from the clock start to the goal circle: 10 - 0.1 - 1 = 8.9 m at least
    assert barn.score_bound(12.0, 0.5) == pytest.approx(6.0 / (8.9 / 0.5))
    # a jitter of 5 cm per axis can bring the start 7.07 cm nearer
    assert barn.score_bound(12.0, 0.5, 0.05) == pytest.approx(6.0 / ((8.9 - 0.05 * 2**0.5) / 0.5))
    assert barn.score_bound(12.0, 2.0) == 0.5  # 4.45 s < 2 OT = 12 s: the cap
    assert barn.score_bound(12.0, 0.1) == 0.125  # 89 s > 8 OT = 48 s: the floor
