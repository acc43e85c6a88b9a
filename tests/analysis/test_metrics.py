"""Metrics against numbers worked out by hand from the synthetic ledgers (see conftest)."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest
from scipy.stats import binomtest

import analysis
from analysis import metrics
from navtuner_cli import params as P
from tests.analysis.conftest import make_episode, write_run


def test_wilson_known_values():
    # Textbook 95 % Wilson intervals (Newcombe 1998 / Brown, Cai & DasGupta 2001).
    lo, hi = metrics.wilson_interval(8, 10)
    assert (lo, hi) == pytest.approx((0.4902, 0.9433), abs=1e-4)
    lo, hi = metrics.wilson_interval(0, 10)
    assert (lo, hi) == pytest.approx((0.0, 0.2775), abs=1e-4)
    lo, hi = metrics.wilson_interval(10, 10)
    assert (lo, hi) == pytest.approx((0.7225, 1.0), abs=1e-4)
    lo, hi = metrics.wilson_interval(5, 10)
    assert (lo, hi) == pytest.approx((0.2366, 0.7634), abs=1e-4)


def test_wilson_bounds_never_exclude_an_all_or_nothing_rate():
    n = np.arange(1, 200)
    lo, hi = metrics.wilson_interval(n, n)  # 1.0 - 1 ulp for n = 10, 13, 25, ... before
    assert (hi == 1.0).all() and (lo < 1.0).all()
    lo, hi = metrics.wilson_interval(np.zeros_like(n), n)
    assert (lo == 0.0).all() and (hi > 0.0).all()


def test_wilson_matches_scipy_and_vectorises():
    k = np.array([0, 1, 7, 25, 49, 50])
    n = np.array([50, 50, 50, 50, 50, 50])
    lo, hi = metrics.wilson_interval(k, n)
    for ki, ni, a, b in zip(k, n, lo, hi, strict=True):
        ci = binomtest(int(ki), int(ni)).proportion_ci(method="wilson")
        assert (a, b) == pytest.approx((ci.low, ci.high), abs=1e-12)
    lo, hi = metrics.wilson_interval([3, 0], [0, 4])
    assert np.isnan(lo[0]) and np.isnan(hi[0])
    assert lo[1] == 0.0 and 0 < hi[1] < 1


@pytest.fixture
def ev(eval_run):
    return metrics.evaluation_rows(analysis.load(eval_run))


def _sr(stats, scene, fraction, tuner):
    row = stats[(stats.scene == scene) & (stats.fraction == fraction) & (stats.tuner == tuner)]
    assert len(row) == 1
    return row.iloc[0]


def test_success_rates_by_hand(ev):
    stats = metrics.cell_stats(ev, ["scene", "fraction", "tuner"])
    # 3 tuners x 3 levels x 2 worlds; the crashed episode is no failure and no cell entry
    assert len(stats) == 18
    expected = {
        ("maze", "fixed"): (1.0, 0.75, 0.25),
        ("maze", "dqn_2d_scratch"): (1.0, 1.0, 0.5),
        ("maze", "dqn_7d"): (1.0, 1.0, 0.75),
        ("sector", "fixed"): (0.75, 0.5, 0.5),
        ("sector", "dqn_2d_scratch"): (1.0, 0.75, 0.5),
        ("sector", "dqn_7d"): (1.0, 1.0, 0.75),
    }
    for (scene, tuner), srs in expected.items():
        for level, sr in zip((0.0, 0.5, 1.0), srs, strict=True):
            row = _sr(stats, scene, level, tuner)
            assert row["n"] == 4
            assert row["sr"] == pytest.approx(sr)
    row = _sr(stats, "maze", 1.0, "fixed")  # 1 success in 4
    ci = binomtest(1, 4).proportion_ci(method="wilson")
    assert (row["sr_lo"], row["sr_hi"]) == pytest.approx((ci.low, ci.high))
    # mean path over successes only: dqn_7d succeeds on seeds 0, 1, 3 -> 22, 23, 25 m
    assert _sr(stats, "maze", 1.0, "dqn_7d")["path_length"] == pytest.approx(70 / 3)
    assert _sr(stats, "maze", 1.0, "dqn_7d")["time"] == pytest.approx(140 / 3)


def test_delta_sr_by_hand(ev):
    stats = metrics.cell_stats(ev, ["scene", "fraction", "tuner"])
    d = metrics.delta_sr(stats).set_index(["scene", "tuner"])["dsr"]
    assert d[("maze", "fixed")] == pytest.approx(0.75)
    assert d[("maze", "dqn_2d_scratch")] == pytest.approx(0.5)
    assert d[("maze", "dqn_7d")] == pytest.approx(0.25)
    assert d[("sector", "fixed")] == pytest.approx(0.25)
    assert d[("sector", "dqn_2d_scratch")] == pytest.approx(0.5)
    assert d[("sector", "dqn_7d")] == pytest.approx(0.25)
    one = metrics.delta_sr(stats[stats.fraction == 1.0])
    assert one["dsr"].isna().all()  # a single level has no difference


def test_common_success_by_hand(ev):
    common = metrics.common_success(ev)
    means = common.groupby(["scene", "fraction", "tuner"])["path_length"].mean()
    # maze, full level: only seed 0 is completed by all three -> 20, 21, 22 m
    assert means[("maze", 1.0, "fixed")] == pytest.approx(20.0)
    assert means[("maze", 1.0, "dqn_2d_scratch")] == pytest.approx(21.0)
    assert means[("maze", 1.0, "dqn_7d")] == pytest.approx(22.0)
    # maze, half level: seeds 0-2 (fixed's successes) -> dqn_2d 16, 17, 18
    assert means[("maze", 0.5, "dqn_2d_scratch")] == pytest.approx(17.0)
    assert means[("maze", 0.5, "dqn_7d")] == pytest.approx(18.0)
    # sector, full level: fixed {0,1}, dqn_2d {1,2}, dqn_7d {0,1,2} -> seed 1 only
    sector = common[(common.scene == "sector") & (common.fraction == 1.0)]
    assert sorted(sector["seed"].unique()) == [1]
    assert means[("sector", 1.0, "dqn_7d")] == pytest.approx(23.0)
    assert (common["outcome"] == "success").all()
    # every kept scenario has one successful row per tuner
    per = common.groupby(["scene", "fraction", "seed"])["tuner"].nunique()
    assert (per == 3).all()


def test_common_success_requires_methods_that_never_ran(ev):
    # drop dqn_7d's seed-0 run at the maze's full level: seed 0 is no longer common there
    d = ev[~((ev.scene == "maze") & (ev.fraction == 1.0) & (ev.tuner == "dqn_7d") & (ev.seed == 0))]
    common = metrics.common_success(d)
    assert common[(common.scene == "maze") & (common.fraction == 1.0)].empty


def test_obstacle_levels_use_placed_counts(ev):
    lv = metrics.obstacle_levels(ev).set_index(["scene", "fraction"])["placed"]
    # placed = 200 * level - 2 * seed for seeds 0-3
    assert lv[("maze", 0.5)] == pytest.approx(97.0)
    assert lv[("maze", 1.0)] == pytest.approx(197.0)
    assert lv[("sector", 0.0)] == 0.0


def test_evaluation_rows_exclude_sweeps_and_errors(eval_run, sweep_run):
    df = analysis.load([eval_run, sweep_run])
    ev = metrics.evaluation_rows(df)
    assert len(df) == 72 + 1 + 40
    assert len(ev) == 72  # sweep episodes and the crashed one are gone
    assert set(ev["scene"]) == {"maze", "sector"}


def test_evaluation_rows_keep_a_studys_fixed_presets(tmp_path):
    # static_7d is a fixed preset of its own name off the defaults: a setting compared
    # beside the tuners. The package's fixed preset off its defaults is a sweep point.
    eps = []
    for tuner, kind, params in (("fixed", None, {}), ("static_7d", "fixed", {"max_depth": 1.5}),
                                ("fixed", None, {"max_depth": 1.5})):  # fmt: skip
        spec, result = make_episode(tuner=tuner, kind=kind, params=params)
        eps.append(({"tuner": tuner}, spec, result))
    ev = metrics.evaluation_rows(analysis.load([write_run(tmp_path / "presets", eps)]))
    assert sorted(ev["tuner"]) == ["fixed", "static_7d"]
    assert ev.set_index("tuner")["param.max_depth"].to_dict() == {
        "fixed": pytest.approx(P.DEFAULTS.max_depth), "static_7d": 1.5,
    }  # fmt: skip


def test_evaluation_rows_leave_out_a_tuners_perturbed_repeat(tmp_path):
    # family_mode_b ran its problems twice, once with the start moved 0.1 mm (the
    # headroom's noise floor): the paired tables see only the unperturbed runs. A tuner
    # that only ran perturbed keeps its runs.
    import dataclasses

    eps = []
    for tuner, jitter, outcome in (("family_mode_b", 0.0, "success"), ("family_mode_b", 1e-4, "collision"),
                                   ("moved_only", 1e-4, "success")):  # fmt: skip
        spec, result = make_episode(tuner=tuner, kind="fixed", params={"max_depth": 1.5},
                                    outcome=outcome)  # fmt: skip
        spec = dataclasses.replace(spec, world=dataclasses.replace(spec.world, start_jitter=jitter))
        eps.append(({"tuner": tuner, "jitter": jitter}, spec, result))
    df = analysis.load([write_run(tmp_path / "jitter", eps)])
    assert len(df) == 3
    ev = metrics.evaluation_rows(df)
    assert sorted(zip(ev["tuner"], ev["outcome"], strict=True)) == [
        ("family_mode_b", "success"), ("moved_only", "success")]  # fmt: skip


def test_best_and_worst_values_with_ties(sweep_run):
    df = analysis.load(sweep_run)
    best = metrics.best_value(df, "max_depth").set_index("rho")
    assert best.loc[0.75, "value"] == 1.5
    # rho 1.5: 3.0 and 4.5 both succeed 4/4; 4.5 has the shorter mean path (23 < 25 m)
    assert best.loc[1.5, "value"] == 4.5
    worst = metrics.worst_value(df, "max_depth").set_index("rho")
    assert list(worst["value"]) == [4.5, 1.5]
    # planner_frequency rho 1.5: equal SR and path; 1.0 Hz is faster (90 s < 100 s)
    fbest = metrics.best_value(df, "planner_frequency").set_index("rho")
    assert fbest.loc[1.5, "value"] == 1.0
    assert fbest.loc[0.75, "value"] == 0.25


def test_rank_values_puts_values_without_successes_last():
    stats = pd.DataFrame(
        {
            "rho": [1.0, 1.0, 1.0],
            "value": [1.0, 2.0, 3.0],
            "sr": [0.0, 0.0, 0.0],
            "path_length": [np.nan, np.nan, np.nan],
            "time": [np.nan, np.nan, np.nan],
        }
    )
    stats.loc[1, ["sr", "path_length", "time"]] = [0.0, 5.0, 9.0]  # impossible, but ordered
    assert list(metrics.rank_values(stats)["value"]) == [2.0, 1.0, 3.0]


def test_sweep_rows_without_axes_fall_back_to_modal_parameters(sweep_run):
    df = analysis.load(sweep_run)
    only = df[df["swept"] == "max_depth"].assign(swept=None)
    rows = metrics.sweep_rows(only, "max_depth")
    assert len(rows) == 24
    assert metrics.sweep_rows(only, "planner_frequency").empty  # constant there
    via_axes = metrics.value_stats(df, "max_depth")
    fallback = metrics.value_stats(only, "max_depth")
    pd.testing.assert_frame_equal(via_axes, fallback)
