"""Tables I and II, the summary and the renderers, against hand-computed numbers."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest

import analysis
from analysis import metrics, tables


def test_table1_by_hand(sweep_run, eval_run):
    long = tables.sensitivity(analysis.load([sweep_run, eval_run]))
    assert len(long) == 4
    t = long.set_index(["parameter", "rho"])
    r = t.loc[("max_depth", 0.75)]
    assert (r["best"], r["worst"]) == (1.5, 4.5)
    assert r["dSR (%)"] == pytest.approx(50.0)  # 75 % - 25 %
    assert r["dPL (m)"] == pytest.approx(18.0)  # 50 m - 32 m
    assert r["PL span (m)"] == pytest.approx(26.0)  # 58 m - 32 m
    assert r["n"] == 12 and r["values"] == 3
    r = t.loc[("max_depth", 1.5)]
    assert (r["best"], r["worst"]) == (4.5, 1.5)
    assert r["dSR (%)"] == pytest.approx(50.0)
    assert r["dPL (m)"] == pytest.approx(-2.0)  # the worst value's few successes were short
    assert r["PL span (m)"] == pytest.approx(4.0)
    r = t.loc[("planner_frequency", 0.75)]
    assert r["dSR (%)"] == pytest.approx(25.0) and r["dPL (m)"] == pytest.approx(4.0)
    r = t.loc[("planner_frequency", 1.5)]
    assert (r["best"], r["worst"]) == (1.0, 0.25)
    assert r["dSR (%)"] == 0.0 and r["dPL (m)"] == 0.0
    wide = tables.sensitivity_wide(long)
    assert list(wide.columns) == [
        "spacing rho (m)", "d_LA dSR (%)", "d_LA dPL (m)", "d_LA p", "f_GP dSR (%)", "f_GP dPL (m)",
        "f_GP p",
    ]  # fmt: skip
    row = wide.iloc[0]
    assert [
        row[c]
        for c in ("spacing rho (m)", "d_LA dSR (%)", "d_LA dPL (m)", "f_GP dSR (%)", "f_GP dPL (m)")
    ] == (pytest.approx([0.75, 50.0, 18.0, 25.0, 4.0]))
    assert row["d_LA p"] == pytest.approx(t.loc[("max_depth", 0.75), "p (equal SR)"])
    assert t.loc[("planner_frequency", 1.5), "p (equal SR)"] <= 1.0


def test_homogeneity_p_by_hand():
    from scipy.stats import chi2

    # 44, 56, 70, 70, 52 % of 50 runs: chi2 = sum (o - e)^2 / e over both outcomes
    k = np.array([22, 28, 35, 35, 26])
    n = np.full(5, 50)
    e_s = k.sum() / n.sum() * n
    e_f = n - e_s
    stat = (((k - e_s) ** 2) / e_s).sum() + ((((n - k) - e_f) ** 2) / e_f).sum()
    assert stat == pytest.approx(10.77, abs=0.01)
    assert tables.homogeneity_p(k, n) == pytest.approx(chi2.sf(stat, 4))
    assert tables.homogeneity_p(k, n) == pytest.approx(0.029, abs=0.001)
    assert tables.homogeneity_p([27, 32, 30, 32, 29], n) > 0.8  # 54-64 %: no detectable effect
    assert tables.homogeneity_p([5, 5], [5, 5]) == 1.0  # all successes: nothing to tell apart
    assert tables.homogeneity_p([0, 0], [4, 6]) == 1.0
    assert tables.homogeneity_p([3], [4]) == 1.0


def test_table2_by_hand(eval_run, layout_run):
    ev = metrics.evaluation_rows(analysis.load([eval_run, layout_run]))
    wide, long = tables.layout_success(ev)
    assert wide.attrs["fraction"] == 1.0  # the only level run on both layouts
    assert list(wide.index) == ["same", "different"]
    assert list(wide.columns) == ["fixed", "dqn_2d_scratch", "dqn_7d"]
    assert wide.loc["same"].tolist() == [25.0, 50.0, 75.0]
    assert wide.loc["different", "fixed"] == 50.0
    assert wide.loc["different", "dqn_7d"] == 100.0
    assert np.isnan(wide.loc["different", "dqn_2d_scratch"])
    assert set(long["n"]) == {4}
    assert tables.layout_success(metrics.evaluation_rows(analysis.load(eval_run))) is None


def test_summary_by_hand(eval_run):
    ev = metrics.evaluation_rows(analysis.load(eval_run))
    delta = tables.delta_table(tables.success_table(ev))
    s = tables.summary(delta).set_index("tuner")
    assert list(s.index) == ["fixed", "dqn_2d_scratch", "dqn_7d"]
    # fixed: maze (100+75+25)/3, sector (75+50+50)/3 -> mean 62.5 %
    assert s.loc["fixed", "mean SR (%)"] == pytest.approx(62.5)
    assert s.loc["dqn_2d_scratch", "mean SR (%)"] == pytest.approx((250 / 3 + 75) / 2)
    assert s.loc["dqn_7d", "mean SR (%)"] == pytest.approx(275 / 3)
    assert s.loc["fixed", "mean dSR (%)"] == pytest.approx(50.0)  # (75 + 25) / 2
    assert s.loc["dqn_7d", "mean dSR (%)"] == pytest.approx(25.0)


def test_counts_and_errors(eval_run):
    df = analysis.load(eval_run)
    counts = tables.episode_counts(df)
    cell = counts[(counts.world == "maze") & (counts.fraction == 0.5) & (counts.tuner == "dqn_7d")]
    assert cell[["done", "errors"]].iloc[0].tolist() == [4, 1]
    assert counts["done"].sum() == 72
    errs = tables.error_table(df)
    assert len(errs) == 1 and errs.loc[0, "error"] == "RuntimeError: planner diverged"


def test_renderers_escape_and_format():
    df = pd.DataFrame({"name": ["a|b", "<x>"], "value": [1.2345, float("nan")]})
    md = tables.to_markdown(df, {"value": 2})
    assert md.splitlines()[0] == "| name | value |"
    assert "| a\\|b | 1.23 |" in md
    assert "| <x> | - |" in md
    html = tables.to_html(df, 1)
    assert "&lt;x&gt;" in html and "<td>1.2</td>" in html


def test_every_p_column_prints_one_way():
    from analysis.tables import p_text, to_markdown

    assert [p_text(x) for x in (0.0, 1.9e-05, 0.000999, 0.001, 0.0642, 1.0)] == [
        "< 0.001", "< 0.001", "< 0.001", "0.001", "0.064", "1.000"]  # fmt: skip
    assert p_text(float("nan")) == "-" and p_text(None) == "-"
    df = pd.DataFrame({"p_mcnemar": [2e-5], "p McNemar": [0.5], "p dSR (bootstrap)": [0.04],
                       "pairs": [10], "diff": [0.12345]})  # fmt: skip
    row = to_markdown(df, 2).splitlines()[2]
    assert row == "| < 0.001 | 0.500 | 0.040 | 10 | 0.12 |"
