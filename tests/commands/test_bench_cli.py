"""`navtuner bench` through the CLI: the documented figures, consistent with each other."""

import json
import math
from types import SimpleNamespace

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
        assert math.isfinite(bench[key]) and bench[key] > 0, key
    assert bench["episodes"] == 2 and sum(bench["outcomes"].values()) == 2
    assert bench["overrides"] == ["planner.max_depth=2.5"]


def test_figures_agree_with_each_other(bench):
    assert bench["floor_ratio"] == pytest.approx(bench["rtf_full"] / bench["rtf_floor"])
    assert bench["rtf_full"] == pytest.approx(bench["sim_seconds"] / bench["wall_seconds"])
    assert bench["floor_ratio_bound"] == pytest.approx(
        bench["rtf_planners_free"] / bench["rtf_floor"]
    )
    assert bench["replan_ms_p95_maze"] >= bench["replan_ms_median_maze"]
    assert bench["replan_ms_p95_office"] >= bench["replan_ms_median_office"]
    parts = bench["breakdown"]
    assert {"sensing", "egocircle", "global_planner", "local_planner", "other"} <= set(parts)
    assert sum(parts.values()) == pytest.approx(1.0) and min(parts.values()) >= 0


def test_figures_keep_the_order_of_the_work_they_time(bench):
    """Each figure times a subset of the work of the one before it: the full stack,
    the full stack without the two planners, the simulator alone. Planning is most of
    an episode's wall time, so the order holds with a wide margin on a loaded host too."""
    assert bench["rtf_full"] < bench["rtf_planners_free"]
    assert bench["floor_ratio"] < bench["floor_ratio_bound"]
    assert bench["rtf_full"] < bench["rtf_floor"] and bench["floor_ratio"] < 1.0
    planners = bench["breakdown"]["global_planner"] + bench["breakdown"]["local_planner"]
    assert planners > bench["breakdown"]["physics"]
    # Two maze episodes, each ended by the default 300 s timeout at the latest.
    assert 0 < bench["sim_seconds"] <= 2 * 300.0


def _fake_episode(time, wall, timing, replan_ms, outcome="success"):
    from navtuner_cli.experiment.result import EpisodeResult

    result = EpisodeResult(
        outcome=outcome, path_length=1.0, time=time, l_min=1.0, spl=1.0, replans=1,
        wall_time=wall, world="maze", seed=0, tuner="fixed", start=[0.0, 0.0, 0.0],
        goal=[1.0, 1.0], obstacles_requested=0, obstacles_placed=0,
        param_trace=[{"t": 0.0}], extra={"timing": {**timing, "wall": wall}, "replan_ms": replan_ms},
    )  # fmt: skip
    return SimpleNamespace(result=result, commands=[(0.5, 0.0)])


@pytest.fixture
def recorded_bench(monkeypatch):
    """`run_bench` over stand-in episodes whose parts are known: (figures, what the
    stand-ins were asked)."""
    from navtuner_cli.experiment import performance as B

    maze = {
        0: _fake_episode(30.0, 10.0, {"sensing": 2.0, "physics": 1.0, "tuner": 0.5,
                                      "global_planner": 3.0, "local_planner": 2.0}, [10.0, 20.0, 30.0]),
        1: _fake_episode(20.0, 5.0, {"sensing": 1.0, "physics": 0.5, "tuner": 0.5,
                                     "global_planner": 1.0, "local_planner": 1.0}, [40.0]),
    }  # fmt: skip
    free_wall = {0: 4.0, 1: 2.0}
    floor = {0: (8.0, 0.1), 1: (6.0, 0.05)}
    asked = {"floor": [], "office": [], "warm": []}

    def run_episode(spec):
        if spec.seed == 9999:  # the warm-up: no figure may include it
            asked["warm"].append(spec.episode.timeout)
            return _fake_episode(2.0, 100.0, {"sensing": 50.0}, [9999.0]).result
        asked["office"].append((spec.world.name, spec.seed))
        return _fake_episode(60.0, 6.0, {}, [5.0, 15.0]).result

    monkeypatch.setattr(B, "limit_threads", lambda: None)
    monkeypatch.setattr(B, "run_episode", run_episode)
    monkeypatch.setattr(B, "simulate", lambda spec: maze[spec.seed])
    monkeypatch.setattr(
        B, "planners_free_run",
        lambda spec, commands, trace: (maze[spec.seed].result.outcome,
                                       maze[spec.seed].result.time, free_wall[spec.seed]),
    )  # fmt: skip

    def floor_run(spec, sim_seconds):
        asked["floor"].append(sim_seconds)
        return floor[spec.seed]

    monkeypatch.setattr(B, "floor_run", floor_run)
    return B.run_bench(episodes=2, office_episodes=1), asked


def test_figures_are_ratios_of_the_summed_recorded_parts(recorded_bench):
    b, asked = recorded_bench
    sim, wall = 30.0 + 20.0, 10.0 + 5.0  # summed over episodes, not a mean of ratios
    floor = (8.0 + 6.0) / (0.1 + 0.05)
    assert (b["sim_seconds"], b["wall_seconds"]) == (sim, wall)
    assert b["rtf_full"] == pytest.approx(50.0 / 15.0)
    assert b["rtf_floor"] == pytest.approx(14.0 / 0.15)
    assert b["floor_ratio"] == pytest.approx((50.0 / 15.0) / (14.0 / 0.15))
    assert b["rtf_planners_free"] == pytest.approx(50.0 / 6.0)
    assert b["floor_ratio_bound"] == pytest.approx((50.0 / 6.0) / floor)
    assert b["breakdown"] == pytest.approx({
        "sensing": 3.0 / 15, "physics": 1.5 / 15, "tuner": 1.0 / 15,
        "global_planner": 4.0 / 15, "local_planner": 3.0 / 15, "other": 2.5 / 15,
    })  # fmt: skip
    assert sum(b["breakdown"].values()) == pytest.approx(1.0)
    assert b["replan_ms_median_maze"] == 25.0 and b["replan_ms_p95_maze"] == pytest.approx(38.5)
    assert (b["replan_ms_median_office"], b["replan_ms_p95_office"]) == (10.0, 14.5)
    assert b["outcomes"] == {"success": 2} and b["episodes"] == 2


def test_the_floor_runs_a_quarter_of_each_episode_at_least_6_s(recorded_bench):
    _, asked = recorded_bench
    assert asked["floor"] == [30.0 / 4, 6.0]  # 20 s / 4 = 5 s is below the 6 s floor
    assert asked["office"] == [("office", 0)] and asked["warm"] == [2.0]


def test_a_replay_that_drives_another_episode_is_refused(monkeypatch, recorded_bench):
    from navtuner_cli.experiment import performance as B

    monkeypatch.setattr(B, "planners_free_run", lambda spec, c, t: ("collision", 3.0, 1.0))
    with pytest.raises(RuntimeError, match="seed 0: replaying the episode's commands ended in"):
        B.run_bench(episodes=2, office_episodes=1)


def test_floor_run_scans_once_per_local_cycle_for_the_asked_sim_time(monkeypatch):
    """The floor loop on the real simulator, timed by a controlled clock."""
    from navtuner_cli.config import load_spec
    from navtuner_cli.experiment import performance as B
    from navtuner_cli.sim.simulator import Simulator

    spec = load_spec(["world=maze", "obstacles.fraction=1.0", "seed=2"])
    cycle = 1.0 / spec.planner.local_rate
    sub_steps = round(cycle / spec.robot.dt)
    calls = {"scan": 0, "step": [], "reset": 0}
    scan, step, reset = Simulator.scan, Simulator.step, Simulator.reset

    def counted_scan(self):
        calls["scan"] += 1
        return scan(self)

    def counted_step(self, v, w, n=1):
        calls["step"].append(n)
        return step(self, v, w, n)

    def counted_reset(self, *a, **k):
        calls["reset"] += 1
        return reset(self, *a, **k)

    monkeypatch.setattr(Simulator, "scan", counted_scan)
    monkeypatch.setattr(Simulator, "step", counted_step)
    monkeypatch.setattr(Simulator, "reset", counted_reset)
    ticks = iter([100.0, 102.5])
    monkeypatch.setattr(B, "time", SimpleNamespace(perf_counter=lambda: next(ticks)))

    simulated, wall = B.floor_run(spec, sim_seconds=6.0)
    assert wall == 2.5  # the clock read once before the loop and once after it
    assert set(calls["step"]) == {sub_steps}  # one local cycle of physics steps per call
    assert calls["scan"] == len(calls["step"])  # a scan before every cycle
    # The loop ends at the first cycle that reaches the asked time; a collision ends a
    # cycle early and restarts the robot (reset), so without one every cycle is whole.
    assert 6.0 <= simulated < 6.0 + cycle + 1e-9
    if calls["reset"] == 1:
        assert len(calls["step"]) == math.ceil(round(6.0 / cycle, 9))
        assert simulated == pytest.approx(len(calls["step"]) * sub_steps * spec.robot.dt)
    else:
        assert len(calls["step"]) >= math.ceil(round(6.0 / cycle, 9))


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
