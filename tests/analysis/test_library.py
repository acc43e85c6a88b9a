"""Building a library of complementary settings: the greedy rule against cases by hand."""

from __future__ import annotations

import dataclasses

import pandas as pd
import pytest

import analysis
from analysis import library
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
