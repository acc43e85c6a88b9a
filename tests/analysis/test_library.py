"""Building a library of complementary settings: the greedy rule against cases by hand."""

from __future__ import annotations

import dataclasses

import numpy as np
import pandas as pd
import pytest

import analysis
from analysis import library
from navtuner_cli import stats
from tests.analysis.conftest import make_episode, write_run


def _matrix(cols: dict[str, str]) -> pd.DataFrame:
    return pd.DataFrame({k: [c == "S" for c in v] for k, v in cols.items()})


def test_greedy_takes_the_best_single_then_the_most_complementary():
    s = _matrix({
        "a": "SSSSSSCCCC",  # 6: best single
        "b": "SSSSSCSCCC",  # 6 - 1 = 5 shared with a, adds seed 6 only
        "c": "CCCCCCCSSC",  # 2: adds seeds 7, 8
        "d": "SSSSSSSCCC",  # 7: the best single after all
    })  # fmt: skip
    got = library.choose(s, k=4, min_gain=0.0)
    assert [m["name"] for m in got] == ["d", "c"]  # a and b add nothing to d
    assert [m["adds"] for m in got] == [7, 2]
    assert [m["coverage"] for m in got] == pytest.approx([0.7, 0.9])


def test_greedy_ties_go_to_the_higher_rate_then_the_name_and_k_and_min_gain_stop_it():
    s = _matrix({"z": "SSSSCCCC", "x": "CCCCSCCC", "y": "SSSSCSCC", "w": "CCCCCSCC"})
    # y is best (5); x and w each add one problem: x (rate 1) and w (rate 1) tie -> name
    assert [m["name"] for m in library.choose(s, k=3, min_gain=0.0)] == ["y", "x"]
    assert [m["name"] for m in library.choose(s, k=1)] == ["y"]
    # one problem of eight is 12.5 %: below a 20 % minimum gain, no second member
    assert [m["name"] for m in library.choose(s, k=3, min_gain=0.2)] == ["y"]
    with pytest.raises(ValueError):
        library.choose(s, k=0)


def _episodes(table, cells=(("uniform", 0.75), ("nonuniform", 1.0)), jitter=0.0):
    eps = []
    for (name, params), per_cell in table.items():
        for (placement, rho), outcomes in zip(cells, per_cell, strict=True):
            for seed, o in enumerate(outcomes):
                spec, result = make_episode(
                    fraction=1.0, rho=rho, placement=placement, seed=seed, params=dict(params),
                    outcome="success" if o == "S" else "collision", tuner=name, kind="fixed",
                )  # fmt: skip
                spec = dataclasses.replace(
                    spec, world=dataclasses.replace(spec.world, start_jitter=jitter)
                )
                eps.append(({}, spec, result))
    return eps


def test_build_pools_the_cells_keeps_named_presets_and_records_rates(tmp_path):
    table = {
        ("m_b", (("max_depth", 1.5),)): ("SSSSC", "SSSSS"),  # 9 / 10
        ("fixed", ()): ("SSCCC", "SSSCC"),  # DV 5 / 10, adds nothing
        ("m_c", (("inflation_dist", 0.6),)): ("CCCCS", "CCCCC"),  # adds uniform seed 4
    }
    eps = _episodes(table)
    # a perturbed re-run of m_b is the noise floor's, not a candidate
    eps += _episodes({("m_b", (("max_depth", 1.5),)): ("CCCCC", "CCCCC")}, jitter=1e-4)
    lib = library.build(analysis.load([write_run(tmp_path / "r", eps)]), k=3, min_gain=0.0)
    assert [m["name"] for m in lib["members"]] == ["m_b", "m_c"]
    assert lib["problems"] == 10 and lib["best_of_k"] == pytest.approx(1.0)
    b = lib["members"][0]
    assert b["sr"] == pytest.approx(0.9)
    assert b["sr_cells"] == pytest.approx({"maze, rho 0.75, 100 %": 0.8, "maze, non-uniform, 100 %": 1.0})
    assert b["params"]["max_depth"] == 1.5 and len(b["params"]) == 7
    assert isinstance(b["params"]["feasibility_check_no_poses"], int)
    assert {c["name"] for c in lib["candidates"]} == {"m_b", "m_c", "DV"}
    assert lib["seeds"] == [0, 4]
    from navtuner_cli.policy import library as lib_file

    lib_file.validate(lib)  # a valid file's content


def test_build_refuses_candidates_without_shared_problems(tmp_path):
    a = _episodes({("m_a", ()): ("SS", "SS")})
    b = [e for e in _episodes({("m_b", (("max_depth", 1.5),)): ("SS", "SS")})]
    for _, spec, _ in b:
        spec.seed += 10
    b = [({}, s, r) for _, s, r in b]
    with pytest.raises(ValueError, match="share no problem"):
        library.build(analysis.load([write_run(tmp_path / "r", a + b)]))


def test_auc_and_its_standard_error_by_hand():
    assert stats.auc([1, 2, 3, 4], [False, False, True, True]) == 1.0
    assert stats.auc([4, 3, 2, 1], [False, False, True, True]) == 0.0
    assert stats.auc([1, 1, 1, 1], [False, True, False, True]) == 0.5  # ties count half
    assert np.isnan(stats.auc([1, 2], [True, True]))
    # Hanley-McNeil at A = 0.5 with 50 + 50: (0.25 + 49/12 + 49/12) / 2500
    assert stats.auc_se(0.5, 50, 50) == pytest.approx(np.sqrt((0.25 + 98 / 12) / 2500))


def test_predictability_finds_a_winner_the_metrics_give_away_and_not_a_random_one(tmp_path):
    # 120 problems. "a" (the best) succeeds on a random 75 %. "c" wins exactly where a
    # fails on the high seeds and loses on part of a's low-seed successes: where one of
    # them succeeds, c wins on the high seeds, which the synthetic dispersion and
    # tortuosity (rising with the seed) give away. "b" flips a's outcome on random
    # high-seed problems: whether b wins there is a's coin, which nothing measures.
    rng = np.random.default_rng(5)
    n = 120
    seed = np.arange(n)
    a = rng.random(n) < 0.75
    b = np.where((seed >= 60) & (rng.random(n) < 0.4), ~a, a)
    c = np.where((seed >= 60) & ~a, True, np.where((seed < 60) & a & (rng.random(n) < 0.6), False, a))
    eps = []
    for name, ok, d_la in (("a", a, 1.5), ("b", b, 2.5), ("c", c, 3.5)):
        for k in range(n):
            spec, result = make_episode(fraction=1.0, rho=0.75, seed=k, tuner=name, kind="fixed",
                                        params={"max_depth": d_la},
                                        outcome="success" if ok[k] else "collision")  # fmt: skip
            eps.append(({}, spec, result))
    t = library.predictability(analysis.load([write_run(tmp_path / "p", eps)])).set_index("setting")
    assert list(t.index) == ["a", "b", "c"]
    assert t.loc["a", "n"] == n and t.loc["a", "positives"] == a.sum()
    assert t.loc["b", "n"] == (a != b).sum() and t.loc["b", "positives"] == (b & ~a).sum()
    assert t.loc["c", "auc"] > 0.9
    assert abs(t.loc["b", "auc"] - 0.5) < 2.5 * t.loc["b", "auc_se"]


def test_the_report_draws_the_predictability_of_fixed_settings_on_shared_problems(tmp_path):
    from analysis import report

    eps = []
    for name, d_la in (("a", 1.5), ("b", 2.5)):
        for k in range(40):
            ok = (k % 3 != 0) if name == "a" else (k % 2 == 0)
            spec, result = make_episode(fraction=1.0, rho=0.75, seed=k, tuner=name, kind="fixed",
                                        params={"max_depth": d_la},
                                        outcome="success" if ok else "collision")  # fmt: skip
            eps.append(({}, spec, result))
    run = write_run(tmp_path / "p", eps)
    rep = report.build([run], tmp_path / "report")
    text = (tmp_path / "report" / "headroom_predictability.md").read_text()
    assert "succeeds (all problems)" in text and "| b " in text
    assert not any(n.startswith("Headroom predictability") for n in rep.notes)
