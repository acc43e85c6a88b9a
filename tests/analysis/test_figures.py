"""Figure functions: panels, lines, bars and the numbers they draw."""

from __future__ import annotations

import matplotlib
import numpy as np
import pytest
from conftest import train_log

import analysis
from analysis import figures, loading, metrics, style, value_selection

matplotlib.use("Agg")


@pytest.fixture
def ev(eval_run):
    return metrics.evaluation_rows(analysis.load(eval_run))


def _visible(fig):
    return [ax for ax in fig.axes if ax.get_visible()]


def _fonts_ok(fig):
    from matplotlib.text import Text

    sizes = [t.get_fontsize() for t in fig.findobj(Text) if t.get_visible() and t.get_text()]
    return min(sizes) >= style.FONT_MIN


def test_success_rate_panels_lines_and_values(ev):
    fig = figures.success_rate(ev)
    axes = _visible(fig)
    assert len(axes) == 3  # maze, sector, dSR bars
    maze, sector, bars = axes
    assert maze.get_title() == "Maze" and sector.get_title() == "Sector"
    assert [len(ax.lines) for ax in (maze, sector)] == [3, 3]
    by_label = {c.get_label(): c for c in maze.containers}
    line = by_label["DV (egoTEB)"].lines[0]
    assert list(line.get_ydata()) == pytest.approx([100.0, 75.0, 25.0])
    assert np.mean(line.get_xdata()) == pytest.approx((0 + 97 + 197) / 3, abs=5)
    assert line.get_color() == style.tuner_color("fixed")
    heights = sorted(round(p.get_height()) for p in bars.patches)
    assert heights == [25, 25, 25, 50, 50, 75]  # dSR per world and tuner
    legend = fig.legends[0]
    assert [t.get_text() for t in legend.get_texts()] == ["DV (egoTEB)", "2D-DQN scratch", "7D-DQN"]
    w, _ = fig.get_size_inches()
    assert w == pytest.approx(2 * style.PANEL_WIDTH)
    assert _fonts_ok(fig)


def test_success_rate_splits_layouts(eval_run, layout_run):
    ev = metrics.evaluation_rows(analysis.load([eval_run, layout_run]))
    fig = figures.success_rate(ev)
    titles = [ax.get_title() for ax in _visible(fig)]
    assert titles[:3] == ["Maze (layout 0)", "Maze (layout 1)", "Sector"]
    assert len(_visible(fig)) == 4
    assert len(_visible(fig)[1].lines) == 2  # only fixed and dqn_7d ran layout 1


def test_path_metric_rows(ev):
    fig = figures.path_metric(ev, "path_length")
    axes = _visible(fig)
    assert len(axes) == 4  # 2 worlds x (own successes, common successes)
    assert all(len(ax.lines) == 3 for ax in axes)
    own_maze, _, common_maze, common_sector = axes
    fixed = [ln for ln in own_maze.lines if ln.get_label() == "DV (egoTEB)"][0]
    assert list(fixed.get_ydata()) == pytest.approx([11.5, 16.0, 20.0])
    dqn7 = [ln for ln in own_maze.lines if ln.get_label() == "7D-DQN"][0]
    assert dqn7.get_ydata()[-1] == pytest.approx(70 / 3)
    dqn7c = [ln for ln in common_maze.lines if ln.get_label() == "7D-DQN"][0]
    assert list(dqn7c.get_ydata()) == pytest.approx([13.5, 18.0, 22.0])
    time = figures.path_metric(ev, "time")
    t7 = [ln for ln in _visible(time)[3].lines if ln.get_label() == "7D-DQN"][0]
    assert t7.get_ydata()[-1] == pytest.approx(46.0)  # sector, seed 1 only: 2 * 23 m
    assert "path length (m)" in own_maze.get_ylabel()
    assert _fonts_ok(fig)
    with pytest.raises(ValueError):
        figures.path_metric(ev, "energy")


def test_navtuner_bars_and_printed_numbers(ev):
    fig = figures.navtuner(ev)
    (ax,) = fig.axes
    assert len(ax.patches) == 12  # 3 systems x 2 worlds x (SR bar, dSR bar)
    texts = [t.get_text() for t in ax.texts]
    # fixed: maze mean SR 66.7 with dSR 75; sector 58.3 with dSR 25
    for number in ("67", "75", "58", "25", "92", "83"):
        assert number in texts
    labels = [t.get_text() for t in ax.get_xticklabels()]
    assert labels == ["M", "S"] * 3
    assert _fonts_ok(fig)
    with pytest.raises(ValueError, match="NavTuner"):
        figures.navtuner(ev[ev.tuner == "fixed"])


def test_best_values_figure(sweep_run):
    table = value_selection.build(analysis.load(sweep_run))
    fig = figures.best_values(table)
    axes = _visible(fig)
    assert len(axes) == 2
    assert [len(ax.lines) for ax in axes] == [1, 1]
    assert list(axes[0].lines[0].get_ydata()) == [1.5, 4.5]
    assert list(axes[1].lines[0].get_ydata()) == [0.25, 1.0]
    assert axes[0].get_ylabel() == "d_LA (m)"
    assert _fonts_ok(fig)


def test_training_figure(tmp_path):
    logs = {
        "dqn_7d": loading.read_train_log(train_log(tmp_path / "a.csv", 40)),
        "dqn_2d_scratch": loading.read_train_log(train_log(tmp_path / "b.csv", 30)),
    }
    assert np.isnan(logs["dqn_7d"]["loss"].iloc[0])  # empty before learning starts
    fig = figures.training(logs)
    ret, sr, eps, loss = fig.axes
    assert len(ret.lines) == 4  # raw and running mean per log
    assert [len(ax.lines) for ax in (sr, eps, loss)] == [2, 2, 2]
    assert ret.lines[1].get_color() == style.tuner_color("dqn_7d")
    with pytest.raises(ValueError):
        figures.training({})


def test_empty_evaluation_raises(ev):
    with pytest.raises(ValueError):
        figures.success_rate(ev.iloc[0:0])


def test_style_is_stable():
    assert style.tuner_label("fixed") == "DV (egoTEB)"
    assert style.tuner_label("oracle") == "BV oracle"
    a, b = style.tuner_style("my_new_tuner"), style.tuner_style("my_new_tuner")
    assert a == b and a.color not in {s.color for s in style.TUNERS.values()}
    assert style.tuner_order(["zeta", "dqn_7d", "fixed"]) == ["fixed", "dqn_7d", "zeta"]


def test_style_of_the_derived_presets_and_training_seeds():
    assert style.tuner_label("static_7d") == "static 7D"
    assert style.tuner_label("static_2d") == "static 2D"
    assert style.tuner_label("dqn_7d_s1_mode") == "7D mode (s1)"
    assert style.tuner_label("dqn_7d_s2") == "7D-DQN (s2)"
    # a mode preset wears its policy's colour, dotted
    assert style.tuner_color("dqn_7d_s1_mode") == style.tuner_color("dqn_7d_s1")
    assert style.tuner_style("dqn_7d_s1_mode").linestyle == ":"
    # an unlisted training seed of a listed preset is named after it
    assert style.tuner_style("dqn_7d_s3").label == "7D-DQN (s3)"
    assert style.tuner_style("dqn_2d_warm_s1").short == "DQN WS s1"
    assert style.seed_variant("dqn_7d_s12") == ("dqn_7d", 12)
    assert style.seed_variant("dqn_7d_s1_mode") is None
    fam = style.tuner_families(["dqn_7d_mode", "fixed", "oracle", "regressor_cnn", "dqn_2d_long_s2",
                                "dqn_7d_s1", "mine"], {"mine": "fixed"})  # fmt: skip
    assert fam == {
        "fixed settings": ["fixed", "dqn_7d_mode", "mine"],
        "oracle + supervised": ["oracle", "regressor_cnn"],
        "2D DQN": ["dqn_2d_long_s2"],
        "7D DQN": ["dqn_7d_s1"],
    }
    assert style.tuner_family("something_else") == "other"
