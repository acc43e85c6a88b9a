"""Training-seed groups and their spread against counts worked out by hand."""

from __future__ import annotations

import math

import pytest
from scipy import stats

import analysis
from analysis import metrics, training_seeds
from tests.analysis.conftest import make_episode, write_run

# Level 1.0 (non-uniform), seeds 0-19; successful seeds 0 .. n-1 for the n below.
#              maze  sector   pooled (40)
#   fixed        8     12       20        DV
#   static_7d   12      6       18        best fixed: maze static_7d, sector and pooled DV
#   dqn_7d      18     20       38
#   dqn_7d_s1   12     12       24
#   dqn_7d_s2   14     10       24
SUCCESSES = {
    ("fixed", None): {"maze": 8, "sector": 12},
    ("static_7d", "fixed"): {"maze": 12, "sector": 6},
    ("dqn_7d", None): {"maze": 18, "sector": 20},
    ("dqn_7d_s1", None): {"maze": 12, "sector": 12},
    ("dqn_7d_s2", None): {"maze": 14, "sector": 10},
}


@pytest.fixture
def ev(tmp_path):
    eps = []
    for (tuner, kind), worlds in SUCCESSES.items():
        params = {"max_depth": 1.5} if tuner == "static_7d" else {}
        for world, n in worlds.items():
            for seed in range(20):
                spec, result = make_episode(
                    world=world, fraction=1.0, tuner=tuner, kind=kind, params=params, seed=seed,
                    placement="nonuniform", outcome="success" if seed < n else "collision",
                )  # fmt: skip
                eps.append(({"world": world, "tuner": tuner}, spec, result))
    return metrics.evaluation_rows(analysis.load([write_run(tmp_path / "seeds", eps)]))


def test_groups_by_name():
    names = ["dqn_7d_s2", "dqn_7d", "dqn_7d_s10", "dqn_7d_s1", "dqn_2d_long_s1", "dqn_7d_s1_mode",
             "dqn_7d_sx", "fixed", "dqn_2d_warm"]  # fmt: skip
    # dqn_2d_long_s1 has no dqn_2d_long: no group; k sorts as a number (s10 last)
    assert training_seeds.groups(names) == {
        "dqn_7d": ["dqn_7d", "dqn_7d_s1", "dqn_7d_s2", "dqn_7d_s10"]
    }
    assert training_seeds.groups(["dqn_7d", "dqn_2d_long", "dqn_2d_long_s3", "dqn_7d_s1"]) == {
        "dqn_2d_long": ["dqn_2d_long", "dqn_2d_long_s3"], "dqn_7d": ["dqn_7d", "dqn_7d_s1"],
    }  # fmt: skip
    assert training_seeds.groups(["dqn_7d", "fixed"]) == {}


def test_t_interval_by_hand():
    lo, hi = training_seeds.t_interval([0.5, 0.2, 0.3])
    sd = math.sqrt(((1 / 6) ** 2 + (2 / 15) ** 2 + (1 / 30) ** 2) / 2)
    half = 4.302652729911275 * sd / math.sqrt(3)
    assert (lo, hi) == pytest.approx((1 / 3 - half, 1 / 3 + half))
    assert stats.t.ppf(0.975, 2) == pytest.approx(4.302652729911275)
    assert all(math.isnan(x) for x in training_seeds.t_interval([0.4]))


def test_spread_by_hand(ev):
    t = training_seeds.spread(ev)
    assert list(t.columns) == list(training_seeds.COLUMNS)
    assert list(dict.fromkeys(t["scene"])) == ["maze", "sector", "all scenes"]
    maze = t[t["scene"] == "maze"].set_index("tuner")
    assert list(maze.index) == ["dqn_7d", "dqn_7d_s1", "dqn_7d_s2", "mean of 3 trainings"]
    assert set(maze["reference"]) == {"static_7d"}
    assert list(maze["diff_dv"][:3]) == pytest.approx([0.5, 0.2, 0.3])
    assert list(maze["diff_ref"][:3]) == pytest.approx([0.3, 0.0, 0.1])
    # dqn_7d: 10 seeds only it solved against DV, 6 against static_7d
    assert maze.loc["dqn_7d", "p_dv"] == pytest.approx(2 / 1024)
    assert maze.loc["dqn_7d", "p_ref"] == pytest.approx(2 / 64)
    assert maze.loc["dqn_7d_s2", "p_dv"] == pytest.approx(2 / 64)
    assert list(maze["above_dv"]) == ["yes", "no", "yes", "2 of 3"]
    assert list(maze["above_ref"]) == ["yes", "no", "no", "1 of 3"]
    mean = maze.loc["mean of 3 trainings"]
    assert mean["sr"] == pytest.approx(44 / 60) and mean["diff_dv"] == pytest.approx(1 / 3)
    lo, hi = training_seeds.t_interval([0.5, 0.2, 0.3])
    assert (mean["diff_dv_lo"], mean["diff_dv_hi"]) == pytest.approx((lo, hi))
    assert lo < 0 < hi  # two of three trainings clear DV, yet the mean's interval holds 0
    assert mean["diff_ref"] == pytest.approx(0.4 / 3)
    assert math.isnan(mean["p_dv"]) and math.isnan(mean["n_pairs"])
    sector = t[t["scene"] == "sector"].set_index("tuner")
    assert set(sector["reference"]) == {"fixed"}
    assert list(sector["diff_dv"][:3]) == pytest.approx([0.4, 0.0, -0.1])
    assert list(sector["diff_ref"][:3]) == pytest.approx([0.4, 0.0, -0.1])
    pooled = t[t["scene"] == "all scenes"].set_index("tuner")
    assert set(pooled["reference"]) == {"fixed"}  # DV 20 / 40 beats static_7d 18 / 40
    assert list(pooled["n_pairs"][:3]) == [40, 40, 40]
    assert list(pooled["diff_dv"][:3]) == pytest.approx([18 / 40, 4 / 40, 4 / 40])
    assert pooled.loc["dqn_7d", "sr"] == pytest.approx(38 / 40)


def test_no_group_is_a_reason_not_a_table(ev):
    with pytest.raises(ValueError, match="no training-seed variants"):
        training_seeds.spread(ev[~ev["tuner"].str.contains("_s")])
    with pytest.raises(ValueError, match="no DV"):
        training_seeds.spread(ev[ev["tuner"] != "fixed"])
