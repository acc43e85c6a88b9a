"""`navtuner bench` through the CLI: the documented figures, consistent with each other."""

import json

import pytest
from typer.testing import CliRunner

from navtuner_cli.cli import app

runner = CliRunner()


@pytest.fixture(scope="module")
def bench():
    r = runner.invoke(
        app, ["bench", "planner.max_depth=2.5", "--episodes", "2", "--office", "1", "--json"]
    )
    assert r.exit_code == 0, r.output
    return json.loads(r.stdout)


def test_json_has_the_documented_figures(bench):
    for key in (
        "rtf_full",
        "rtf_floor",
        "floor_ratio",
        "rtf_planners_free",
        "floor_ratio_bound",
        "replan_ms_median_maze",
        "replan_ms_median_office",
    ):
        assert bench[key] > 0
    assert bench["episodes"] == 2 and sum(bench["outcomes"].values()) == 2
    assert bench["overrides"] == ["planner.max_depth=2.5"]


def test_figures_agree_with_each_other(bench):
    assert bench["floor_ratio"] == pytest.approx(bench["rtf_full"] / bench["rtf_floor"])
    assert bench["rtf_full"] == pytest.approx(bench["sim_seconds"] / bench["wall_seconds"])
    assert bench["floor_ratio_bound"] == pytest.approx(
        bench["rtf_planners_free"] / bench["rtf_floor"]
    )
    assert bench["replan_ms_p95_maze"] >= bench["replan_ms_median_maze"]
    parts = bench["breakdown"]
    assert {"sensing", "egocircle", "global_planner", "local_planner", "other"} <= set(parts)
    assert sum(parts.values()) == pytest.approx(1.0) and min(parts.values()) >= 0


def test_replaying_the_recorded_commands_drives_the_same_episode():
    from navtuner_cli.config import load_spec
    from navtuner_cli.experiment.episode import simulate
    from navtuner_cli.experiment.performance import planners_free_run

    spec = load_spec(["world=maze", "obstacles.fraction=1.0", "seed=3", "episode.timeout=12"])
    run = simulate(spec)
    assert len(run.commands) == len(run.result.path) - 1  # one command per local cycle
    outcome, sim_time, wall = planners_free_run(spec, run.commands, run.result.param_trace)
    assert (outcome, sim_time) == (run.result.outcome, run.result.time) and wall > 0
    # Other commands drive another episode: standing still cannot reach the goal.
    stand = [(0.0, 0.0)] * len(run.commands)
    outcome, sim_time, _ = planners_free_run(spec, stand, run.result.param_trace)
    assert outcome == "timeout"


@pytest.mark.parametrize(
    "args",
    [
        ["robot=nosuchrobot", "--episodes", "1", "--office", "1"],
        ["--office", "0"],
        ["--episodes", "0"],
    ],
)
def test_bad_input_is_one_line_and_exit_2(args):
    r = runner.invoke(app, ["bench", *args])
    assert r.exit_code == 2 and len(r.output.strip().splitlines()) == 1, r.output
