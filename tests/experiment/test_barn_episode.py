"""BARN episodes: the run's clock (starts at 0.1 m from the start), the time limit
counted from it, and the score in the result."""

from __future__ import annotations

import math

import pytest

from navtuner_cli.config import load_spec
from navtuner_cli.experiment.episode import run_episode
from navtuner_cli.worlds import barn


def test_a_barn_run_scores_from_its_clock():
    r = run_episode(load_spec(["world=barn", "world.index=0", "seed=400000"]))
    assert r.outcome == "success"
    # the clock starts between the two path samples around the 0.1 m crossing
    sx, sy = r.start[:2]
    away = [math.hypot(x - sx, y - sy) for _, x, y in r.path]
    k = next(i for i, d in enumerate(away) if d >= 0.1)
    assert r.path[k - 1][0] <= r.clock_start <= r.path[k][0]
    assert 0.0 < r.clock_start < 2.0
    assert r.barn_time == pytest.approx(r.time - r.clock_start, abs=1e-9)
    ot = barn.load_world(barn.DATA_FILE, 0).path_length / barn.REFERENCE_SPEED
    assert r.barn_score == pytest.approx(ot / min(max(r.barn_time, 2 * ot), 8 * ot), rel=1e-12)
    # a Turtlebot at 0.5 m/s needs at least 8.83 m / 0.5 m/s: below the 0.5 cap
    assert r.barn_time > 8.83 / 0.5 and r.barn_score < 0.5


def test_the_time_limit_counts_from_the_clock_start():
    r = run_episode(load_spec(["world=barn", "world.index=0", "seed=400000", "episode.timeout=3"]))
    assert r.outcome == "timeout" and r.barn_score == 0.0
    assert r.clock_start > 0.0
    assert 3.0 <= r.barn_time < 3.0 + 0.2 + 1e-9  # to the end of the last 0.2 s cycle
    assert r.time == pytest.approx(r.clock_start + r.barn_time)


def test_other_worlds_have_no_score_and_a_clock_from_zero():
    r = run_episode(load_spec(["seed=3", "episode.timeout=2"]))
    assert r.barn_score is None and r.barn_time is None and r.clock_start == 0.0
    assert r.time == pytest.approx(2.0)
