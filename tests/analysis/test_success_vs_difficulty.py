"""Success against world difficulty: correlations, bins and means computed by hand."""

from __future__ import annotations

import math

import numpy as np
import pytest
from conftest import make_episode, write_run

import analysis
from analysis import by_difficulty, metrics, report
from navtuner_cli.worlds.difficulty import METRICS


def _episodes():
    """Maze levels 0 / 1, seeds 0-9, tuners fixed and oracle on the same worlds.
    Dispersion = 2 + seed + 4 * level; closest obstacle = 1 / (1 + level);
    fixed succeeds on seeds 0-5 at level 0 and 0-1 at level 1, the oracle on all."""
    out = []
    for level in (0.0, 1.0):
        for seed in range(10):
            for tuner in ("fixed", "oracle"):
                ok = tuner == "oracle" or seed < (6 if level == 0 else 2)
                spec, result = make_episode(
                    fraction=level, seed=seed, tuner=tuner, placed=int(200 * level),
                    outcome="success" if ok else "collision",
                )  # fmt: skip
                result.difficulty = {
                    "distance_closest_obstacle": 1.0 / (1.0 + level),
                    "average_visibility": 3.0 - level,
                    "dispersion": 2.0 + seed + 4.0 * level,
                    "characteristic_dimension": 2.0,
                    "tortuosity": 1.0 + 0.1 * seed,
                }
                axes = {"obstacles.fraction": level, "tuner": tuner}
                out.append((axes, spec, result))
    return out


@pytest.fixture
def ev(tmp_path):
    return metrics.evaluation_rows(analysis.load(write_run(tmp_path / "d", _episodes())))


def test_point_biserial_is_pearson_of_success_and_value(ev):
    corr = by_difficulty.correlations(ev).set_index(["tuner", "metric"])
    fixed = ev[ev.tuner == "fixed"]
    ok = (fixed.outcome == "success").to_numpy(float)
    disp = fixed["difficulty.dispersion"].to_numpy(float)
    row = corr.loc[("fixed", "dispersion [-]")]
    assert row["r_pb"] == pytest.approx(np.corrcoef(ok, disp)[0, 1])
    assert row["r_pb"] < -0.5 and row["p"] < 0.01 and row["n"] == 20
    assert row["SR (%)"] == pytest.approx(40.0)
    # Constant metric, or a tuner that always succeeds: no correlation to speak of.
    assert math.isnan(corr.loc[("fixed", "characteristic dimension [m]"), "r_pb"])
    assert (
        corr.loc[("oracle", "dispersion [-]"), "r_pb"]
        != corr.loc[("oracle", "dispersion [-]"), "r_pb"]
    )
    assert "obstacles placed" in set(corr.reset_index()["metric"])


def test_binned_success_rates_and_wilson_bounds(ev):
    fixed = ev[ev.tuner == "fixed"]
    b = by_difficulty.binned(fixed, "obstacles_placed", bins=5)
    # Two distinct values: two bins, 6 of 10 and 2 of 10.
    assert b["n"].tolist() == [10, 10] and b["successes"].tolist() == [6, 2]
    lo, hi = metrics.wilson_interval(6, 10)
    assert (b.loc[0, "sr_lo"], b.loc[0, "sr_hi"]) == pytest.approx((lo, hi))
    b = by_difficulty.binned(fixed, "difficulty.dispersion", bins=4)
    assert b["n"].sum() == 20 and len(b) == 4
    assert (np.diff(b["x"]) > 0).all() and b["sr"].iloc[0] > b["sr"].iloc[-1]


def test_means_per_world_and_level_count_each_world_once(ev):
    m = by_difficulty.means_table(ev)
    assert m["worlds"].tolist() == [10, 10]  # both tuners drove the same 10 worlds
    assert m["DCO [m]"].tolist() == pytest.approx([1.0, 0.5])
    assert m["Disp"].tolist() == pytest.approx([6.5, 10.5])
    assert m["placed"].tolist() == [0.0, 200.0]


def test_report_draws_the_section_and_notes_old_ledgers(ev, tmp_path):
    rep = report.build(tmp_path / "d", tmp_path / "out")
    assert any(i.id == "difficulty" for i in rep.items)
    assert (tmp_path / "out" / "difficulty_success.png").is_file()
    assert (tmp_path / "out" / "difficulty_correlation.md").read_text().count("| fixed |") == 6
    old = [(a, s, r) for a, s, r in _episodes()]
    for _, _, r in old:
        r.difficulty = {}
    rep = report.build(write_run(tmp_path / "old", old), tmp_path / "out2")
    assert not any(i.id == "difficulty" for i in rep.items)
    assert any(n.startswith("Difficulty: not drawn") for n in rep.notes)


def test_labels_cover_the_metrics():
    assert set(by_difficulty.LABELS) == set(METRICS) == set(by_difficulty.SHORT)
