"""The headline (mean SR / dSR over scenes vs DV, beside the paper) and Table II with
intervals, against numbers worked out by hand."""

from __future__ import annotations

import numpy as np
import pytest

import analysis
from analysis import headline, metrics
from tests.analysis.conftest import make_episode, write_run

# Per (world, fraction): successes out of 10 seeds for DV, the 2D and the 7D tuner.
COUNTS = {
    ("maze", 0.0): (10, 10, 10),
    ("maze", 1.0): (4, 6, 9),
    ("campus", 0.0): (10, 10, 10),
    ("campus", 1.0): (8, 8, 10),
}
TUNERS = ("fixed", "dqn_2d_scratch", "dqn_7d")


def _episodes():
    eps = []
    for (world, fraction), counts in COUNTS.items():
        for tuner, k in zip(TUNERS, counts, strict=True):
            for seed in range(10):
                outcome = "success" if seed < k else "collision"
                eps.append(
                    (
                        {},
                        *make_episode(
                            world=world, fraction=fraction, tuner=tuner, seed=seed, outcome=outcome
                        ),
                    )
                )
    return eps


@pytest.fixture
def ev(tmp_path):
    return metrics.evaluation_rows(analysis.load([write_run(tmp_path / "h", _episodes())]))


def test_headline_means_and_differences_by_hand(ev):
    t = headline.headline(ev, boot=400).set_index("system")
    assert list(t.index) == ["egoTEB (DV)", "2D NavTuner", "7D NavTuner"]
    assert t.loc["2D NavTuner", "tuner"] == "dqn_2d_scratch"  # no dqn_2d_long in the data
    # DV: maze (100 + 40) / 2 = 70, campus (100 + 80) / 2 = 90 -> 80; dSR (60 + 20) / 2 = 40
    assert t.loc["egoTEB (DV)", "SR (%)"] == pytest.approx(80.0)
    assert t.loc["egoTEB (DV)", "dSR (%)"] == pytest.approx(40.0)
    # 7D: (95 + 100) / 2 = 97.5; dSR (10 + 0) / 2 = 5
    assert t.loc["7D NavTuner", "SR (%)"] == pytest.approx(97.5)
    assert t.loc["7D NavTuner", "dSR (%)"] == pytest.approx(5.0)
    assert t.loc["7D NavTuner", "SR - DV"] == pytest.approx(17.5)
    assert t.loc["7D NavTuner", "dSR - DV"] == pytest.approx(-35.0)
    # 7 discordant pairs, all for the 7D tuner: exact McNemar p = 2 / 2^7
    assert t.loc["7D NavTuner", "p McNemar"] == pytest.approx(2 / 2**7)
    assert t.loc["2D NavTuner", "p McNemar"] == pytest.approx(0.5)  # 2 vs 0
    for s in t.index:
        assert t.loc[s, "SR lo"] <= t.loc[s, "SR (%)"] <= t.loc[s, "SR hi"]
        assert t.loc[s, "dSR lo"] <= t.loc[s, "dSR (%)"] <= t.loc[s, "dSR hi"]
    assert t.loc["7D NavTuner", "dSR - DV hi"] < 0  # a 35-point drop on 10 seeds is clear
    # Two scenes here: the paper's five-scene means are not set beside them.
    assert t[["paper SR (%)", "paper dSR (%)"]].isna().all().all()


def test_the_papers_numbers_stand_beside_a_five_scene_mean(tmp_path):
    eps = []
    for world in ("maze", "campus", "sector", "office"):
        for layout in ((0, 1) if world == "maze" else (None,)):
            for tuner, k in zip(TUNERS, (6, 7, 9), strict=True):
                for fraction in (0.0, 1.0):
                    for seed in range(4):
                        kw = {"layout": layout} if layout is not None else {}
                        eps.append(({}, *make_episode(world=world, fraction=fraction, tuner=tuner,
                                                      seed=seed, outcome="success" if seed < k * 0.4 else "collision", **kw)))  # fmt: skip
    ev = metrics.evaluation_rows(analysis.load([write_run(tmp_path / "five", eps)]))
    t = headline.headline(ev, boot=50).set_index("system")
    assert t["scenes"].iloc[0] == 5
    assert t.loc["7D NavTuner", "paper SR (%)"] == 96.3 and t.loc["egoTEB (DV)", "paper dSR (%)"] == 19.5


def test_headline_is_none_without_a_navtuner(ev):
    assert headline.headline(ev[ev["tuner"] == "fixed"]) is None


def test_table2_paired_intervals_and_tests(tmp_path):
    eps = []
    for layout, (k_dv, k_t) in ((0, (5, 9)), (1, (6, 6))):
        for seed in range(10):
            for tuner, k in (("fixed", k_dv), ("dqn_2d_scratch", k_t)):
                outcome = "success" if seed < k else "collision"
                eps.append(
                    (
                        {},
                        *make_episode(
                            layout=layout, fraction=1.0, tuner=tuner, seed=seed, outcome=outcome
                        ),
                    )
                )
    ev = metrics.evaluation_rows(analysis.load([write_run(tmp_path / "t2", eps)]))
    t = headline.table2_paired(ev).set_index(["walls", "tuner"])
    same = t.loc[("same", "dqn_2d_scratch")]
    assert same["SR (%)"] == pytest.approx(90.0) and same["SR - DV"] == pytest.approx(40.0)
    assert same["p McNemar"] == pytest.approx(2 / 2**4)  # 4 discordant, all one way
    assert same["SR lo"] < 90.0 < same["SR hi"]
    assert same["paper SR (%)"] == 81
    diff = t.loc[("different", "dqn_2d_scratch")]
    assert diff["SR - DV"] == pytest.approx(0.0) and diff["p McNemar"] == pytest.approx(1.0)
    assert np.isnan(t.loc[("same", "fixed"), "SR - DV"])


def test_a_scene_with_one_level_has_no_spread_and_counts_in_the_mean_sr_only():
    from analysis.headline import _summaries

    srs = {
        ("maze", 0.0): np.array([1.0, 0.9]),
        ("maze", 1.0): np.array([0.6, 0.8]),
        ("office", 0.5): np.array([0.5, 0.5]),  # an unfinished scene: one level
    }
    sr, dsr = _summaries(srs, ["maze", "office"])
    np.testing.assert_allclose(sr, [(0.8 + 0.5) / 2, (0.85 + 0.5) / 2])
    np.testing.assert_allclose(dsr, [0.4, 0.1])  # the maze's spread alone, not halved by 0


def test_one_level_per_world_gives_a_headline_without_dsr_and_a_figure(tmp_path):
    from analysis import figures

    one_level = [e for e in _episodes() if e[1].obstacles.fraction == 1.0]
    ev = metrics.evaluation_rows(analysis.load([write_run(tmp_path / "one", one_level)]))
    t = headline.headline(ev, boot=100).set_index("system")
    assert t.loc["egoTEB (DV)", "SR (%)"] == pytest.approx((40 + 80) / 2)
    assert np.isnan(t["dSR (%)"]).all()
    assert t["p dSR (bootstrap)"].isna().all()  # no p for a spread that is not there (it printed 0.0)
    fig = figures.headline(t.reset_index())  # drawn, the dSR panel says why it is empty
    assert "needs 2+ levels per world" in [x.get_text() for x in fig.axes[1].texts]
