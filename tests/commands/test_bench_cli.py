"""`navtuner bench` through the CLI: the documented figures, consistent with each other."""

import json

import pytest
from typer.testing import CliRunner

from navtuner_cli.cli import app

runner = CliRunner()


@pytest.fixture(scope="module")
def bench():
    r = runner.invoke(app, ["bench", "--episodes", "2", "--office", "1", "--json"])
    assert r.exit_code == 0, r.output
    return json.loads(r.stdout)


def test_json_has_the_documented_figures(bench):
    for key in (
        "rtf_full",
        "rtf_floor",
        "floor_ratio",
        "replan_ms_median_maze",
        "replan_ms_median_office",
    ):
        assert bench[key] > 0
    assert bench["episodes"] == 2 and sum(bench["outcomes"].values()) == 2


def test_figures_agree_with_each_other(bench):
    assert bench["floor_ratio"] == pytest.approx(bench["rtf_full"] / bench["rtf_floor"])
    assert bench["rtf_full"] == pytest.approx(bench["sim_seconds"] / bench["wall_seconds"])
    assert bench["replan_ms_p95_maze"] >= bench["replan_ms_median_maze"]
    parts = bench["breakdown"]
    assert {"sensing", "egocircle", "global_planner", "local_planner", "other"} <= set(parts)
    assert sum(parts.values()) == pytest.approx(1.0) and min(parts.values()) >= 0
