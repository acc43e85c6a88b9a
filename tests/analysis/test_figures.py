"""Figure functions: panels, lines, bars and the numbers they draw."""

from __future__ import annotations

import matplotlib
import numpy as np
import pytest
from conftest import make_episode, train_log, write_run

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


def _dv_line(ax):
    (line,) = [ln for ln in ax.lines if ln.get_color() == style.REFERENCE_COLOR]
    return line


def test_success_rate_panels_lines_and_values(ev):
    fig = figures.success_rate(ev)
    axes = _visible(fig)
    # rows maze, sector, dSR; columns 2D DQN, 7D DQN (fixed settings hold DV alone: no column)
    assert len(axes) == 6
    maze2d, maze7d, sector2d, sector7d, dsr2d, dsr7d = axes
    assert maze2d.get_ylabel() == "Maze\nSR (%)" and sector2d.get_ylabel() == "Sector\nSR (%)"
    assert [len(ax.lines) for ax in (maze2d, maze7d, sector2d, sector7d)] == [2, 2, 2, 2]
    for ax in (maze2d, maze7d):  # DV, grey, in every panel
        assert list(_dv_line(ax).get_ydata()) == pytest.approx([100.0, 75.0, 25.0])
    for ax in (sector2d, sector7d):
        assert list(_dv_line(ax).get_ydata()) == pytest.approx([75.0, 50.0, 50.0])
    assert np.mean(_dv_line(maze2d).get_xdata()) == pytest.approx((0 + 97 + 197) / 3)
    (scratch,) = maze2d.containers
    assert scratch.get_label() == "2D-DQN scratch"
    assert list(scratch.lines[0].get_ydata()) == pytest.approx([100.0, 100.0, 50.0])
    assert scratch.lines[0].get_color() == style.tuner_color("dqn_2d_scratch")
    assert len(maze2d.collections) >= 1  # DV's Wilson band
    # dSR: dots per family, DV a grey dash per scene
    assert list(dsr2d.lines[0].get_ydata()) == pytest.approx([50.0, 50.0])
    assert list(dsr7d.lines[0].get_ydata()) == pytest.approx([25.0, 25.0])
    (dashes,) = [c for c in dsr7d.collections if c.get_segments()]
    assert [seg[0][1] for seg in dashes.get_segments()] == pytest.approx([75.0, 25.0])
    assert [t.get_text() for t in dsr2d.get_xticklabels()] == ["M", "S"]
    legends = [maze2d.get_legend(), maze7d.get_legend()]
    assert [lg.get_title().get_text() for lg in legends] == ["2D DQN", "7D DQN"]
    assert [t.get_text() for t in legends[0].get_texts()] == ["DV (egoTEB)", "2D-DQN scratch"]
    assert [t.get_text() for t in legends[1].get_texts()] == ["DV (egoTEB)", "7D-DQN"]
    assert all(ax.get_legend() is None for ax in axes[2:])  # one legend per column
    w, _ = fig.get_size_inches()
    assert w == pytest.approx(2 * style.PANEL_WIDTH)
    assert _fonts_ok(fig)


def test_success_rate_splits_layouts(eval_run, layout_run):
    ev = metrics.evaluation_rows(analysis.load([eval_run, layout_run]))
    fig = figures.success_rate(ev)
    labels = [ax.get_ylabel() for ax in _visible(fig)]
    assert labels[0:5:2] == ["Maze (layout 0)\nSR (%)", "Maze (layout 1)\nSR (%)", "Sector\nSR (%)"]
    assert len(_visible(fig)) == 8  # 3 scenes + dSR, 2 families
    layout1_2d, layout1_7d = _visible(fig)[2:4]
    assert (len(layout1_2d.lines), len(layout1_7d.lines)) == (1, 2)  # dqn_2d_scratch never ran it
    assert "one level:\nno dSR" in [t.get_text() for t in _visible(fig)[6].texts]


def _family_ev(tmp_path):
    """Maze, levels 0 / 1, seeds 0-1: every tuner of the study's evaluation succeeds on
    seed 0 only, DV on both seeds."""
    tuners = {
        "fixed": None, "static_7d": "fixed", "static_2d": "fixed", "dqn_7d_mode": "fixed",
        "dqn_7d_s1_mode": "fixed", "dqn_7d_s2_mode": "fixed", "oracle": None,
        "classifier_linear": "classifier", "classifier_mlp": "classifier",
        "classifier_cnn": "classifier", "regressor_linear": "regressor",
        "regressor_mlp": "regressor", "regressor_cnn": "regressor", "dqn_2d_scratch": None,
        "dqn_2d_warm": None, "dqn_2d_long": None, "dqn_2d_long_s1": None,
        "dqn_2d_long_s2": None, "dqn_7d": None, "dqn_7d_s1": None, "dqn_7d_s2": None,
    }  # fmt: skip
    eps = []
    for t, kind in tuners.items():
        params = {"max_depth": 1.5} if kind == "fixed" else {}
        for level in (0.0, 1.0):
            for seed in range(2):
                ok = seed == 0 or t == "fixed"
                spec, result = make_episode(fraction=level, tuner=t, kind=kind, params=params,
                                            seed=seed, outcome="success" if ok else "collision",
                                            placement="nonuniform", placed=round(200 * level))  # fmt: skip
                eps.append(({"tuner": t}, spec, result))
    return metrics.evaluation_rows(analysis.load([write_run(tmp_path / "fam", eps)])), tuners


def test_families_are_columns_with_dv_in_each(tmp_path):
    ev, tuners = _family_ev(tmp_path)
    assert len(set(ev["tuner"])) == 21
    columns = figures.family_columns(ev)
    assert list(columns) == ["fixed settings", "oracle + supervised", "2D DQN", "7D DQN"]
    assert columns["fixed settings"] == ["static_7d", "static_2d", "dqn_7d_mode",
                                         "dqn_7d_s1_mode", "dqn_7d_s2_mode"]  # fmt: skip
    assert columns["7D DQN"] == ["dqn_7d", "dqn_7d_s1", "dqn_7d_s2"]
    for fig in (figures.success_rate(ev), figures.path_metric(ev, "path_length")):
        top = [ax for ax in _visible(fig) if ax.get_legend() is not None]
        assert [ax.get_legend().get_title().get_text() for ax in top] == list(columns)
        for ax, (family, members) in zip(top, columns.items(), strict=True):
            texts = [t.get_text() for t in ax.get_legend().get_texts()]
            assert texts == ["DV (egoTEB)", *[style.tuner_label(m) for m in members]], family
            assert len(members) <= 7
            colors = [style.tuner_color(m) for m in members]
            assert len(set(colors)) == len(colors) and style.REFERENCE_COLOR not in colors
        assert _fonts_ok(fig)
    fig = figures.success_rate(ev)
    (static7d,) = [c for c in _visible(fig)[0].containers if c.get_label() == "static 7D"]
    assert list(static7d.lines[0].get_ydata()) == pytest.approx([50.0, 50.0])
    assert list(_dv_line(_visible(fig)[3]).get_ydata()) == pytest.approx([100.0, 100.0])
    # A family with no tuner in the data gets no column.
    only = ev[ev["tuner"].isin(["fixed", "dqn_7d", "dqn_7d_s1"])]
    assert list(figures.family_columns(only)) == ["7D DQN"]
    assert len(_visible(figures.success_rate(only))) == 2  # one scene + dSR


def test_path_metric_rows(ev):
    fig = figures.path_metric(ev, "path_length")
    axes = _visible(fig)
    assert len(axes) == 8  # (own, common successes) x 2 scenes x 2 families
    own_maze2d, own_maze7d = axes[0], axes[1]
    common_maze7d, common_sector7d = axes[5], axes[7]
    assert all(len(ax.lines) == 2 for ax in axes)  # DV and the family's one tuner
    assert list(_dv_line(own_maze2d).get_ydata()) == pytest.approx([11.5, 16.0, 20.0])
    dqn7 = [ln for ln in own_maze7d.lines if ln.get_label() == "7D-DQN"][0]
    assert dqn7.get_ydata()[-1] == pytest.approx(70 / 3)
    dqn7c = [ln for ln in common_maze7d.lines if ln.get_label() == "7D-DQN"][0]
    assert list(dqn7c.get_ydata()) == pytest.approx([13.5, 18.0, 22.0])
    time = figures.path_metric(ev, "time")
    t7 = [ln for ln in _visible(time)[7].lines if ln.get_label() == "7D-DQN"][0]
    assert t7.get_ydata()[-1] == pytest.approx(46.0)  # sector, seed 1 only: 2 * 23 m
    assert axes[6].get_ylabel() == "Sector\npath length (m)"  # the row's first column only
    assert common_sector7d.get_ylabel() == ""
    assert own_maze2d.get_ylabel() == "Maze\npath length (m)"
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
