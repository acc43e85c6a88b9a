"""The static tuner: picks the static_best.json entry of the episode's scene and holds it."""

from __future__ import annotations

import json
import os

import pytest
from tuner_helpers import context, observation
from typer.testing import CliRunner

from navtuner_cli import params as P
from navtuner_cli.cli import app
from navtuner_cli.errors import NavTunerError
from navtuner_cli.policy import static_best
from navtuner_cli.spec import EpisodeSpec, ObstacleSpec, PlannerSpec, TunerSpec, WorldSpec
from navtuner_cli.tuners import lookup
from navtuner_cli.tuners.registry import make_tuner
from navtuner_cli.tuners.static import StaticTuner


def _entry(world, placement, params, rho=1.0, per="level", fractions=(1.0,)):
    return {
        "study": f"{world}_{placement}",
        "world": world,
        "placement": placement,
        "rho": rho,
        "per": per,
        "fractions": list(fractions),
        "params": params,
        "objective": {"sr": 0.5, "spl": 0.4, "successes": 5, "episodes": 10, "value": 0.53},
        "seeds": list(range(20000, 20010)),
    }


TABLE = {
    "format": static_best.FORMAT,
    "entries": [
        _entry("maze", "uniform", {"max_depth": 1.5, "planner_frequency": 0.5}, rho=0.75),
        _entry("maze", "nonuniform", {"max_depth": 2.0, "planner_frequency": 0.25}),
        _entry(
            "campus",
            "nonuniform",
            {"max_depth": 4.0, "inflation_dist": 0.8},
            per="world",
            fractions=(0.5, 1.0),
        ),
    ],
}


def _write(path, table=TABLE):
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(json.dumps(table))
    return path


def _spec(world="maze", placement="uniform", rho=0.75, fraction=1.0, count=None, planner=None):
    return EpisodeSpec(
        world=WorldSpec(name=world, max_obstacles=200),
        obstacles=ObstacleSpec(placement=placement, rho=rho, fraction=fraction, count=count),
        planner=planner or PlannerSpec(),
    )


def test_a_world_without_random_obstacles_is_one_condition_at_every_level():
    # BARN: the search ran at level 100 %, the test protocol at 0 %; the same worlds
    entry = _entry("barn", "uniform", {"max_depth": 2.5}, fractions=(1.0,))
    barn = EpisodeSpec(world=WorldSpec(name="barn", index=6, max_obstacles=0),
                       obstacles=ObstacleSpec(fraction=0.0))  # fmt: skip
    assert static_best.matches(entry, barn)
    assert not static_best.matches(entry, _spec("maze", fraction=1.0, rho=1.0))
    assert not static_best.matches(_entry("maze", "uniform", {}, fractions=(1.0,)), _spec(fraction=0.0, rho=1.0))


def _tuner(path):
    return StaticTuner(TunerSpec(name="static", kind="static", best_values=str(path)))


@pytest.mark.parametrize(
    ("spec", "expected"),
    [
        (_spec(), {"max_depth": 1.5, "planner_frequency": 0.5}),
        (_spec(count=200), {"max_depth": 1.5, "planner_frequency": 0.5}),  # 200 of 200 = 100 %
        (_spec(placement="nonuniform", rho=1.0), {"max_depth": 2.0, "planner_frequency": 0.25}),
        # A per-world entry holds at any level, even one it was not searched at.
        (_spec("campus", "nonuniform", fraction=0.25), {"max_depth": 4.0, "inflation_dist": 0.8}),
    ],
)
def test_applies_the_entry_of_the_episode_scene_over_the_planner_values(tmp_path, spec, expected):
    tuner = _tuner(_write(tmp_path / "static_best.json"))
    planner = PlannerSpec(feasibility_check_no_poses=10, selection_cost_hysteresis=1.4)
    spec = _spec(spec.world.name, spec.obstacles.placement, spec.obstacles.rho,
                 spec.obstacles.fraction, spec.obstacles.count, planner)  # fmt: skip
    start = tuner.reset(context(spec))
    want = P.from_mapping(expected, base=P.DEFAULTS.replace(
        feasibility_check_no_poses=10, selection_cost_hysteresis=1.4))  # fmt: skip
    assert start == want
    # Held for the whole episode, whatever is applied or sensed.
    assert tuner.act(observation(params=P.DEFAULTS, t=40.0)) == want


@pytest.mark.parametrize(
    ("spec", "words"),
    [
        (_spec(rho=1.0), "no static setting for maze, uniform rho 1 m, 100 %"),
        (_spec(fraction=0.5), "maze, uniform rho 0.75 m, 50 %"),
        (_spec("office", "nonuniform"), "no static setting for office"),
    ],
)
def test_an_episode_no_entry_fits_is_refused_with_one_line(tmp_path, spec, words):
    tuner = _tuner(_write(tmp_path / "static_best.json"))
    with pytest.raises(NavTunerError) as err:
        tuner.reset(context(spec))
    msg = str(err.value)
    assert words in msg and "campus, nonuniform, all levels" in msg and "\n" not in msg


@pytest.mark.parametrize(
    ("table", "words"),
    [
        ({"format": "other", "entries": []}, "format is not"),
        ({"format": static_best.FORMAT, "entries": []}, "no entries"),
        (
            {**TABLE, "entries": [{**TABLE["entries"][0], "params": {"max_depth": 1.7}}]},
            "max_depth=1.7 is not one of its bins",
        ),
        ({**TABLE, "entries": [{**TABLE["entries"][0], "per": "room"}]}, "per must be one of"),
    ],
)
def test_a_bad_file_is_refused(tmp_path, table, words):
    path = _write(tmp_path / "static_best.json", table)
    with pytest.raises(NavTunerError, match="not a valid static_best.json") as err:
        _tuner(path)
    assert words in str(err.value)


def test_newest_file_under_runs_dir_when_unset_and_resolved_to_an_absolute_path(
    tmp_path, nothing_shipped
):
    runs = tmp_path / "runs"
    spec = TunerSpec(name="static", kind="static")
    with pytest.raises(NavTunerError, match="navtuner tune-static"):
        make_tuner(spec, runs)
    old = _write(runs / "a" / "static_best.json")
    new = _write(runs / "b" / "static_best.json")
    os.utime(old, (1, 1))
    assert make_tuner(spec, runs).path == new
    resolved = lookup.resolve(spec, runs)
    assert resolved.best_values == str(new.resolve())
    # An oracle run beside it still finds best_values.json, not this file.
    with pytest.raises(NavTunerError, match="best_values.json"):
        lookup.resolve(TunerSpec(name="oracle", kind="oracle"), runs)


def test_a_real_episode_runs_with_the_static_values(tmp_path):
    path = _write(tmp_path / "static_best.json", {
        "format": static_best.FORMAT,
        "entries": [_entry("maze", "uniform", {"max_depth": 1.5, "planner_frequency": 0.25},
                           fractions=(0.0,))],
    })  # fmt: skip
    r = CliRunner().invoke(
        app, ["run", "seed=4", "tuner=static", f"tuner.best_values={path}", "--json"]
    )
    assert r.exit_code == 0, r.output
    out = json.loads(r.stdout)
    assert out["tuner"] == "static" and out["outcome"] == "success"
    assert {(p["max_depth"], p["planner_frequency"]) for p in out["param_trace"]} == {(1.5, 0.25)}


def test_paired_comparison_counts_discordant_pairs_by_hand():
    import pandas as pd
    from scipy.stats import binomtest

    from analysis.static import paired

    # 10 seeds: DV succeeds on 0-5, static on 2-9; b = 2 (seeds 0, 1), c = 4 (seeds 6-9).
    rows = []
    for seed in range(10):
        for tuner, ok in (("fixed", seed < 6), ("static", seed >= 2)):
            rows.append({"status": "done", "world": "maze", "layout": 0, "placement": "uniform",
                         "rho": 0.75, "fraction": 1.0, "seed": seed, "tuner": tuner,
                         "outcome": "success" if ok else "collision"})  # fmt: skip
    # An unpaired static episode (a seed DV did not run) is left out.
    rows.append({**rows[-1], "seed": 99})
    (row,) = paired(pd.DataFrame(rows)).to_dict("records")
    assert row["pairs"] == 10 and (row["only tuner"], row["only baseline"]) == (4, 2)
    assert row["SR (%)"] == 80 and row["SR fixed (%)"] == 60 and row["diff (points)"] == 20
    assert row["p McNemar"] == pytest.approx(binomtest(4, 6, 0.5).pvalue)  # 0.6875
    # Bonett-Price: one pseudo-pair on each discordant count, (4+1)/12 - (2+1)/12 +- ...
    pb, pc = 5 / 12, 3 / 12
    half = 1.959963984540054 * ((pb + pc - (pb - pc) ** 2) / 12) ** 0.5
    assert row["95 % CI low"] == pytest.approx(100 * (pb - pc - half))
    assert row["95 % CI high"] == pytest.approx(100 * (pb - pc + half))
    assert row["condition"] == "maze, uniform rho 0.75, 100 %"
