"""The best-value oracle: reads rho at the robot and applies the collected curves."""

import json
import math

import pytest
from tuner_helpers import TABLE, context, density_world, observation, write_table

from navtuner_cli import params as P
from navtuner_cli.errors import NavTunerError
from navtuner_cli.spec import EpisodeSpec, PlannerSpec, TunerSpec
from navtuner_cli.tuners.oracle import OracleTuner

NAN = math.nan
# 3 x 3 regions of 6 m over [-9, 9]^2, rows = y (bottom row first).
REGIONS = [[0.75, 1.0, NAN], [1.25, 1.5, 2.0], [1.1, 1.2, 0.7]]


def oracle(tmp_path, table=TABLE, planner=None):
    path = write_table(tmp_path / "bv.json", table)
    tuner = OracleTuner(TunerSpec(name="oracle", kind="oracle", best_values=str(path)))
    spec = EpisodeSpec(planner=planner or PlannerSpec())
    world = density_world(REGIONS, area=(-9.0, -9.0, 9.0, 9.0))
    start = tuner.reset(context(spec, world))
    return tuner, start


@pytest.mark.parametrize(
    ("x", "y", "expected"),
    [
        (-6.0, -6.0, (1.5, 1.0)),  # rho 0.75
        (0.0, -6.0, (2.5, 0.5)),  # rho 1.0
        (-6.0, 0.0, (3.5, 0.25)),  # rho 1.25
        (0.0, 0.0, (4.0, 0.25)),  # rho 1.5
        (-6.0, 6.0, (2.5, 0.5)),  # rho 1.1: nearest table rho 1.0
        (0.0, 6.0, (3.5, 0.25)),  # rho 1.2: nearest table rho 1.25
    ],
)
def test_applies_the_curve_at_the_local_rho(tmp_path, x, y, expected):
    planner = PlannerSpec(inflation_dist=0.8, feasibility_check_no_poses=10)
    tuner, _ = oracle(tmp_path, planner=planner)
    out = tuner.act(observation(x, y))
    assert (out.max_depth, out.planner_frequency) == expected
    # Parameters without a curve keep the planner's configured values.
    assert out.inflation_dist == 0.8 and out.feasibility_check_no_poses == 10
    assert out.selection_cost_hysteresis == P.DEFAULTS.selection_cost_hysteresis


@pytest.mark.parametrize(
    ("x", "y"),
    [
        (6.0, -6.0),  # region without obstacles: NaN
        (6.0, 0.0),  # rho 2.0, beyond the table
        (6.0, 6.0),  # rho 0.7, below the table
        (9.5, 0.0),  # outside the density area
    ],
)
def test_no_curve_value_keeps_the_planner_values(tmp_path, x, y):
    planner = PlannerSpec(max_depth=2.0, planner_frequency=0.125)
    tuner, start = oracle(tmp_path, planner=planner)
    out = tuner.act(observation(x, y))
    assert (out.max_depth, out.planner_frequency) == (2.0, 0.125)
    assert out == start


def test_curves_come_from_the_file(tmp_path):
    table = json.loads(json.dumps(TABLE))
    table["parameters"] = {
        "max_depth": {"best": [5.5, 5.0, 4.5, 1.0], "candidates": []},
        "switching_blocking_period": {"best": [8.0, 4.0, 2.0, 1.0], "candidates": []},
        "feasibility_check_no_poses": {"best": [20, 10, 2, 1], "candidates": []},
    }
    tuner, _ = oracle(tmp_path, table=table)
    out = tuner.act(observation(0.0, -6.0))  # rho 1.0
    assert out.max_depth == 5.0 and out.switching_blocking_period == 4.0
    assert out.feasibility_check_no_poses == 10 and isinstance(out.feasibility_check_no_poses, int)
    assert out.planner_frequency == P.DEFAULTS.planner_frequency  # no curve for it here
    assert tuner.last_rho == 1.0


def test_uniform_world_without_obstacles(tmp_path):
    path = write_table(tmp_path / "bv.json")
    tuner = OracleTuner(TunerSpec(name="oracle", kind="oracle", best_values=str(path)))
    world = density_world([[1.0]], requested=0)
    start = tuner.reset(context(EpisodeSpec(), world))
    assert tuner.act(observation(0.0, 0.0)) == start == P.DEFAULTS


def test_missing_or_bad_best_values(tmp_path, nothing_shipped):
    with pytest.raises(NavTunerError, match="no best-values file"):
        OracleTuner(TunerSpec(kind="oracle", best_values=str(tmp_path / "none.json")))
    bad = tmp_path / "bad.json"
    bad.write_text("{not json")
    with pytest.raises(NavTunerError, match="unreadable"):
        OracleTuner(TunerSpec(kind="oracle", best_values=str(bad)))
    table = json.loads(json.dumps(TABLE))
    table["parameters"]["max_depth"]["best"] = [1.5, 2.5]
    short = write_table(tmp_path / "short.json", table)
    with pytest.raises(NavTunerError, match="one number per rho"):
        OracleTuner(TunerSpec(kind="oracle", best_values=str(short)))
    # No path and no collect output under runs/.
    with pytest.raises(NavTunerError, match="navtuner collect"):
        OracleTuner(TunerSpec(kind="oracle"), runs_dir=tmp_path / "runs")


def test_finds_the_latest_collect_output(tmp_path):
    runs = tmp_path / "runs"
    write_table(runs / "old" / "best_values.json")
    table = json.loads(json.dumps(TABLE))
    table["parameters"]["max_depth"]["best"] = [5.5, 5.5, 5.5, 5.5]
    newest = write_table(runs / "new" / "nested" / "best_values.json", table)
    import os

    os.utime(runs / "old" / "best_values.json", (1_000_000, 1_000_000))
    tuner = OracleTuner(TunerSpec(kind="oracle"), runs_dir=runs)
    assert tuner.path == newest
    tuner.reset(context(EpisodeSpec(), density_world([[1.25]])))
    assert tuner.act(observation()).max_depth == 5.5
