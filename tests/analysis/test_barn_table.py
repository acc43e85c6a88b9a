"""BARN's results table (analysis/barn.py) from ledgers with hand-chosen runs, and the
`experiment=barn` protocol it summarises.

Runs (world index: outcome / AT [s] / score), tuner fixed:
  world 0:  S 20 0.30 | S 30 0.20 | C 5 0 | T 100 0
  world 6:  S 10 0.50 | S 14 0.40
  world 12: C 3 0 | T 101 0 | stuck 60 0
  tuner other, world 0: S 25 0.25
plus one error episode (world 6, fixed) that no metric counts, and a maze episode
(no score) that the table leaves out.
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
from conftest import make_episode, write_run

import analysis
from analysis.barn import barn_summary, barn_worlds
from navtuner_cli.config import compose
from navtuner_cli.spec import WorldSpec
from navtuner_cli.worlds import barn

RUNS = {
    ("fixed", 0): [("success", 20.0, 0.30), ("success", 30.0, 0.20), ("collision", 5.0, 0.0),
                   ("timeout", 100.0, 0.0)],
    ("fixed", 6): [("success", 10.0, 0.50), ("success", 14.0, 0.40)],
    ("fixed", 12): [("collision", 3.0, 0.0), ("timeout", 101.0, 0.0), ("stuck", 60.0, 0.0)],
    ("other", 0): [("success", 25.0, 0.25)],
}  # fmt: skip


@pytest.fixture
def barn_run(tmp_path):
    episodes = []
    for (tuner, index), runs in RUNS.items():
        for k, (outcome, at, score) in enumerate(runs):
            spec, result = make_episode(
                tuner=tuner, seed=400000 + k, outcome=outcome, max_obstacles=0
            )
            spec = dataclasses.replace(
                spec, world=WorldSpec(name="barn", index=index, max_obstacles=0)
            )
            result.world, result.barn_score, result.barn_time = "barn", score, at
            result.clock_start, result.time = 0.4, at + 0.4
            episodes.append(({"world.index": index, "tuner": tuner}, spec, result))
    maze_spec, maze = make_episode(seed=9)
    episodes.append(({}, maze_spec, maze))
    err_spec, _ = make_episode(tuner="fixed", seed=400009, max_obstacles=0)
    err_spec = dataclasses.replace(err_spec, world=WorldSpec(name="barn", index=6, max_obstacles=0))
    return write_run(tmp_path / "barn", episodes, errors=[({}, err_spec, "Traceback: boom")])


def test_the_score_columns_load(barn_run):
    df = analysis.load(barn_run)
    b = df[df.world == "barn"]
    assert (
        b["barn_score"].notna().sum() == 10
        and df.loc[df.world == "maze", "barn_score"].isna().all()
    )
    assert set(b["world_index"].dropna()) == {0.0, 6.0, 12.0}
    assert b["barn_time"].dtype.kind == "f"


def test_per_world_rows_by_hand(barn_run):
    per = barn_worlds(analysis.load(barn_run)).set_index(["tuner", "world_index"])
    w0 = per.loc[("fixed", 0)]
    assert w0["runs"] == 4
    assert w0["score"] == pytest.approx(0.125)  # (0.3 + 0.2) / 4
    assert (w0["success"], w0["collision"], w0["timeout"]) == (0.5, 0.25, 0.25)
    assert w0["time"] == pytest.approx(25.0)  # the successes' AT only
    w6 = per.loc[("fixed", 6)]
    assert w6["runs"] == 2 and w6["score"] == pytest.approx(0.45) and w6["time"] == 12.0
    w12 = per.loc[("fixed", 12)]
    assert w12["success"] == 0.0 and w12["timeout"] == pytest.approx(2 / 3)  # stuck counts
    assert np.isnan(w12["time"])
    assert per.loc[("other", 0), "score"] == 0.25


def test_the_summary_averages_over_worlds(barn_run):
    s = barn_summary(analysis.load(barn_run)).set_index("tuner").loc["fixed"]
    assert (s["worlds"], s["runs"]) == (3, 9)
    assert s["score"] == pytest.approx((0.125 + 0.45 + 0.0) / 3)
    assert s["success"] == pytest.approx((0.5 + 1.0 + 0.0) / 3)
    assert s["collision"] == pytest.approx((0.25 + 0.0 + 1 / 3) / 3)
    assert s["timeout"] == pytest.approx((0.25 + 0.0 + 2 / 3) / 3)
    assert s["time"] == pytest.approx((25.0 + 12.0) / 2)  # worlds with a success


def test_the_experiment_is_the_test_protocol():
    cfg = compose(["experiment=barn"])
    assert cfg.world.name == "barn"
    assert list(cfg.sweep.axes.world.index) == list(barn.TEST_WORLDS) == list(range(0, 300, 6))
    assert len(barn.TEST_WORLDS) == 50 and len(barn.TRAIN_WORLDS) == 250
    assert not set(barn.TEST_WORLDS) & set(barn.TRAIN_WORLDS)
    assert cfg.sweep.seeds == barn.TEST_RUNS == 10
    assert cfg.sweep.seed_start == barn.TEST_SEED_START == 400000
    # the test runs' seeds end before the training worlds' begin
    assert barn.TEST_SEED_START + barn.TEST_RUNS <= barn.TRAIN_SEED_START


def test_the_protocol_expands_to_500_distinct_episodes():
    from navtuner_cli.experiment.cells import expand

    cells = expand(compose(["experiment=barn"], resolve=False), ["experiment=barn"])
    assert len(cells) == 500 and len({c.key for c in cells}) == 500
    assert {c.spec.world.index for c in cells} == set(barn.TEST_WORLDS)
    assert {c.spec.seed for c in cells} == set(range(400000, 400010))
    assert all(
        c.spec.episode.timeout == 100.0 and c.spec.planner.goal_tolerance == 1.0 for c in cells
    )


def _paired_runs(tmp_path, robot=None):
    """Worlds 0 and 6, seeds 400000-400003, tuners fixed (DV), mode (fixed kind), dqn:
    DV fails world 0's seeds 0 and 1, mode fails world 6's seed 3, dqn wins everything;
    scores 0.2 (DV), 0.3 (mode), 0.25 (dqn) per success."""
    from navtuner_cli.spec import RobotSpec

    episodes = []
    for tuner, kind, score in (
        ("fixed", "fixed", 0.2),
        ("mode", "fixed", 0.3),
        ("dqn", "dqn", 0.25),
    ):
        for index in (0, 6):
            for k in range(4):
                fail = (tuner == "fixed" and index == 0 and k < 2) or (
                    tuner == "mode" and index == 6 and k == 3
                )
                spec, result = make_episode(tuner=tuner, kind=kind, seed=400000 + k, max_obstacles=0,
                                            outcome="collision" if fail else "success")  # fmt: skip
                spec = dataclasses.replace(
                    spec, world=WorldSpec(name="barn", index=index, max_obstacles=0)
                )
                if robot is not None:
                    spec = dataclasses.replace(spec, robot=RobotSpec(radius=robot))
                result.world, result.barn_score, result.barn_time = (
                    "barn",
                    0.0 if fail else score,
                    20.0,
                )
                episodes.append(({"world.index": index}, spec, result))
    return write_run(tmp_path / f"barn_{robot}", episodes)


def test_barn_pairs_are_per_world_and_seed_and_per_robot(tmp_path):
    from analysis import barn as B
    from analysis import paired

    df = analysis.load([_paired_runs(tmp_path), _paired_runs(tmp_path, robot=0.33)])
    assert set(B.robot_label(df)) == {
        "Turtlebot 2, depth camera 60 deg",
        "radius 0.33 m, field of view 60 deg",
    }
    t = B.barn_paired(df, "fixed").set_index(["robot", "tuner"])
    row = t.loc[("Turtlebot 2, depth camera 60 deg", "dqn")]
    # 8 runs: the same seeds on two worlds are two problems each
    assert (row["runs"], row["tuner_only"], row["reference_only"]) == (8, 2, 0)
    assert row["diff"] == pytest.approx(0.25) and row["sr_reference"] == pytest.approx(0.75)
    # per world: dqn 0.25 on both, DV 0.1 on world 0 and 0.2 on world 6
    assert row["worlds"] == 2 and row["score_diff"] == pytest.approx((0.15 + 0.05) / 2)
    assert (row["worlds_better"], row["worlds_worse"]) == (2, 0)
    # the best fixed setting by mean score: mode (0.3 * 7 / 8) over DV (0.2 * 6 / 8)
    best = B.barn_paired(df, None)
    assert set(best["reference"]) == {"mode"}
    dqn = best.set_index(["robot", "tuner"]).loc[("Turtlebot 2, depth camera 60 deg", "dqn")]
    assert (dqn["tuner_only"], dqn["reference_only"]) == (1, 0)
    # the generic paired tables tell BARN's problems apart by world too
    d = paired.problem_rows(analysis.metrics.add_scene(df[df["robot_radius"] < 0.2]))
    assert len(paired.outcomes(d[d["tuner"] == "fixed"])) == 8


def test_the_report_has_a_barn_section(tmp_path):
    from analysis import report

    run = _paired_runs(tmp_path)
    rep = report.build([run], tmp_path / "rep")
    ids = [i.id for i in rep.items]
    assert "barn" in ids and "barn_difficulty" in ids
    # synthetic runs hold no driven paths: one note, no empty figure
    assert "barn_paths" not in ids
    assert any(
        n.startswith("BARN paths: not drawn (the ledgers hold no driven paths") for n in rep.notes
    )
    text = (tmp_path / "rep" / "barn_table.md").read_text()
    assert "DWA baseline (BARN Challenge README)" in text and "| mode |" in text
    assert (tmp_path / "rep" / "barn_paired_vs_dv.csv").is_file()
