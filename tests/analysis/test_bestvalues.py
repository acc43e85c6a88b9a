"""best_values.json: selection, round trip and validation."""

from __future__ import annotations

import json
import math

import pytest

import analysis
from analysis import value_selection
from navtuner_cli.errors import NavTunerError


@pytest.fixture
def df(sweep_run):
    return analysis.load(sweep_run)


def test_select_best_by_hand(df):
    best = value_selection.select_best(df, "max_depth")
    assert list(best.columns) == ["rho", "value", "sr", "path_length", "time", "n"]
    assert list(best["rho"]) == [0.75, 1.5]
    assert list(best["value"]) == [1.5, 4.5]
    assert list(best["sr"]) == [0.75, 1.0]
    assert list(best["path_length"]) == [32.0, 23.0]  # means over successes
    assert list(best["n"]) == [4, 4]
    f = value_selection.select_best(df, "planner_frequency")
    assert list(f["value"]) == [0.25, 1.0]
    assert list(f["time"]) == [123.0, 90.0]


def test_build_write_read_round_trip(df, tmp_path):
    table = value_selection.build(df)
    assert table["rhos"] == [0.75, 1.5]
    assert table["parameters"]["max_depth"]["best"] == [1.5, 4.5]
    assert table["parameters"]["planner_frequency"]["best"] == [0.25, 1.0]
    cands = table["parameters"]["max_depth"]["candidates"]
    assert len(cands) == 6
    c = next(c for c in cands if c["rho"] == 0.75 and c["value"] == 3.0)
    assert c == {"rho": 0.75, "value": 3.0, "sr": 0.5, "path_length": 58.0, "time": 174.0, "n": 4}
    path = value_selection.write(tmp_path / "x" / "best_values.json", table)
    assert value_selection.read(path) == table
    assert value_selection.curve(table, "max_depth") == ([0.75, 1.5], [1.5, 4.5])
    with pytest.raises(NavTunerError, match="no entry"):
        value_selection.curve(table, "inflation_dist")


def test_value_without_successes_is_written_as_null(tmp_path):
    table = {
        "version": 1,
        "rhos": [1.0],
        "parameters": {
            "max_depth": {
                "best": [2.0],
                "candidates": [
                    {
                        "rho": 1.0,
                        "value": 2.0,
                        "sr": 0.5,
                        "path_length": 20.0,
                        "time": 60.0,
                        "n": 2,
                    },
                    {
                        "rho": 1.0,
                        "value": 5.5,
                        "sr": 0.0,
                        "path_length": None,
                        "time": None,
                        "n": 2,
                    },
                ],
            }
        },
    }
    path = value_selection.write(tmp_path / "b.json", table)
    assert "NaN" not in path.read_text()
    frame = value_selection.candidates_frame(value_selection.read(path))
    assert math.isnan(frame.loc[1, "path_length"])


@pytest.mark.parametrize(
    "mutate, why",
    [
        (lambda t: t.update(version=2), "version"),
        (lambda t: t.update(rhos=[1.5, 0.75]), "increasing"),
        (lambda t: t["parameters"].update(warp_speed={"best": [1, 2]}), "unknown parameter"),
        (lambda t: t["parameters"]["max_depth"].update(best=[1.5]), "one number per rho"),
        (lambda t: t["parameters"]["max_depth"].update(best=[1.5, 9.0]), "outside"),
        (lambda t: t["parameters"]["max_depth"]["candidates"][0].pop("sr"), "lacks"),
    ],
)
def test_validation_rejects(df, tmp_path, mutate, why):
    table = value_selection.build(df)
    mutate(table)
    with pytest.raises(NavTunerError, match=why):
        value_selection.write(tmp_path / "b.json", table)
    (tmp_path / "c.json").write_text(json.dumps(table))
    with pytest.raises(NavTunerError, match=why):
        value_selection.read(tmp_path / "c.json")


def test_read_missing_or_corrupt(tmp_path):
    with pytest.raises(NavTunerError, match="no best-values file"):
        value_selection.read(tmp_path / "nope.json")
    (tmp_path / "bad.json").write_text("{ not json")
    with pytest.raises(NavTunerError, match="unreadable"):
        value_selection.read(tmp_path / "bad.json")


def test_build_without_sweep_is_an_error(eval_run):
    with pytest.raises(NavTunerError, match="no single-parameter sweep"):
        value_selection.build(analysis.load(eval_run))
