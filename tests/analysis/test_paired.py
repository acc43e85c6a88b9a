"""Paired statistics and headroom against counts worked out by hand."""

from __future__ import annotations

import math

import numpy as np
import pytest

import analysis
from analysis import metrics, paired
from tests.analysis.conftest import make_episode, write_run


def test_mcnemar_exact_by_hand():
    assert paired.mcnemar_exact(0, 5) == pytest.approx(2 * 0.5**5)  # 0.0625
    assert paired.mcnemar_exact(5, 0) == pytest.approx(0.0625)
    assert paired.mcnemar_exact(3, 3) == pytest.approx(1.0)
    assert paired.mcnemar_exact(0, 0) == 1.0
    # 1 vs 9 discordant: P(X <= 1) for Binomial(10, 1/2), doubled = 2 * 11 / 1024
    assert paired.mcnemar_exact(1, 9) == pytest.approx(22 / 1024)


def test_paired_interval_properties():
    lo, hi = paired.paired_interval(40, 12, 4, 44)
    assert lo < (12 - 4) / 100 < hi
    nlo, nhi = paired.paired_interval(40, 4, 12, 44)  # swapping the tuners mirrors it
    assert (nlo, nhi) == pytest.approx((-hi, -lo))
    lo, hi = paired.paired_interval(50, 0, 0, 50)  # full agreement: 0, but not a point
    assert lo < 0 < hi and hi - lo < 0.1
    lo, hi = paired.paired_interval(0, 30, 0, 0)  # stays within [-1, 1]
    assert 0.8 < lo < 1 and hi <= 1.0


def test_paired_interval_covers_the_true_difference():
    # 95 % intervals should cover the true paired difference ~95 % of the time.
    rng = np.random.default_rng(0)
    probs = np.array([0.45, 0.15, 0.05, 0.35])  # a, b, c, d: true diff 0.10
    hits = 0
    trials = 1500
    for _ in range(trials):
        a, b, c, d = rng.multinomial(120, probs)
        lo, hi = paired.paired_interval(a, b, c, d)
        hits += lo <= 0.10 <= hi
    assert 0.93 <= hits / trials <= 0.985


def test_detectable_difference_inverts_the_sample_size():
    za, zb = 1.959963984540054, 0.8416212335729143
    for n, psi in ((500, 0.3), (150, 0.5), (2000, 0.1)):
        d = paired.detectable_difference(n, psi)
        needed = (za * math.sqrt(psi) + zb * math.sqrt(psi - d * d)) ** 2 / d**2
        assert needed == pytest.approx(n, rel=1e-3)
    assert paired.detectable_difference(1000, 0.3) < paired.detectable_difference(250, 0.3)
    assert paired.detectable_difference(500, 0.1) < paired.detectable_difference(500, 0.4)
    assert math.isnan(paired.detectable_difference(100, 0.0))
    # Never more than the discordant share: |b - c| / n <= (b + c) / n.
    for n, psi in ((20, 0.10), (28, 0.071), (8, 0.5), (500, 0.3)):
        d = paired.detectable_difference(n, psi)
        assert math.isnan(d) or d <= psi + 1e-9


def test_paired_vs_dv_by_hand(eval_run):
    ev = metrics.evaluation_rows(analysis.load([eval_run]))
    t = paired.paired_vs_dv(ev).set_index(["scene", "level", "tuner"])
    # maze, dqn_2d_scratch vs fixed: 0.5 -> seeds 0123 vs 012 (b=1); 1.0 -> 01 vs 0 (b=1).
    r = t.loc[("maze", "non-uniform, 50 %", "dqn_2d_scratch")]
    assert (r["n_pairs"], r["tuner_only"], r["dv_only"]) == (4, 1, 0)
    assert r["diff"] == pytest.approx(0.25) and r["p_mcnemar"] == pytest.approx(1.0)
    r = t.loc[("maze", "all", "dqn_2d_scratch")]
    assert (r["n_pairs"], r["tuner_only"], r["dv_only"]) == (12, 2, 0)
    assert r["sr_tuner"] == pytest.approx(10 / 12) and r["sr_dv"] == pytest.approx(8 / 12)
    assert r["p_mcnemar"] == pytest.approx(0.5)
    assert r["diff_lo"] < r["diff"] < r["diff_hi"]
    # sector, dqn_2d_scratch at 1.0: 12 vs 01 -> seed 2 only tuner, seed 0 only DV.
    r = t.loc[("sector", "non-uniform, 100 %", "dqn_2d_scratch")]
    assert (r["tuner_only"], r["dv_only"], r["diff"]) == (1, 1, 0.0)
    # The error episode (maze dqn_7d 0.5 seed 4) has no DV partner and no result.
    assert t.loc[("maze", "non-uniform, 50 %", "dqn_7d"), "n_pairs"] == 4
    maze = paired.paired_vs_dv(ev).query("scene == 'maze' and tuner == 'dqn_7d'")
    assert list(maze["level"]) == [
        "non-uniform, 0 %", "non-uniform, 50 %", "non-uniform, 100 %", "all"
    ]  # fmt: skip
    assert list(paired.PAIRED_COLUMNS)[:10] == [
        "scene", "level", "tuner", "n_pairs", "sr_tuner", "sr_dv", "diff", "diff_lo", "diff_hi",
        "p_mcnemar",
    ]  # fmt: skip


def _fixed(seed, outcome, **params):
    return make_episode(
        fraction=1.0, rho=0.75, seed=seed, outcome=outcome, params=params, tuner="fixed"
    )


def test_headroom_by_hand(tmp_path):
    # Seeds 0-4; S/C per configuration.
    table = {
        (): "SSCCC",  # DV: 2 / 5
        (("max_depth", 1.5),): "SCSSC",  # 3 / 5
        (("planner_frequency", 0.5),): "CSCCC",  # 1 / 5
    }
    eps = []
    for params, outcomes in table.items():
        for seed, o in enumerate(outcomes):
            spec, result = _fixed(seed, "success" if o == "S" else "collision", **dict(params))
            eps.append(({}, spec, result))
    h = paired.headroom(analysis.load([write_run(tmp_path / "h", eps)]))
    assert len(h) == 1
    r = h.iloc[0]
    assert (r["configs"], r["n"]) == (3, 5)
    assert r["sr_dv"] == pytest.approx(0.4)
    assert r["best_config"] == "d_LA 1.5" and r["sr_best_config"] == pytest.approx(0.6)
    assert r["sr_best_of_k"] == pytest.approx(0.8)  # seed 4 fails everywhere
    assert r["all_agree"] == pytest.approx(0.2)  # only seed 4


def test_headroom_noise_floor_and_named_presets(tmp_path):
    import dataclasses

    # Seeds 0-9. "family_b" (a named preset) and DV at the reference start; family_b
    # again with its start moved 0.1 mm, flipping seeds 3 and 7: 2 of 10.
    table = {
        ("fixed", (), 0.0): "SSSCCCCCCC",  # DV 3 / 10
        ("family_b", (("max_depth", 1.5),), 0.0): "SSSSSSCCCC",  # 6 / 10
        ("family_b", (("max_depth", 1.5),), 1e-4): "SSSCSSCSCC",  # seeds 3, 7 flip
    }
    eps = []
    for (name, params, jitter), outcomes in table.items():
        for seed, o in enumerate(outcomes):
            spec, result = make_episode(
                fraction=1.0, rho=0.75, seed=seed, outcome="success" if o == "S" else "collision",
                params=dict(params), tuner=name, kind="fixed",
            )  # fmt: skip
            spec = dataclasses.replace(spec, world=dataclasses.replace(spec.world, start_jitter=jitter))
            eps.append(({}, spec, result))
    r = paired.headroom(analysis.load([write_run(tmp_path / "n", eps)])).iloc[0]
    # the perturbed run is not a third configuration: K and best-of-K come from the other two
    assert (r["configs"], r["n"]) == (2, 10)
    assert r["best_config"] == "family_b" and r["sr_best_config"] == pytest.approx(0.6)
    assert r["sr_best_of_k"] == pytest.approx(0.6) and r["gain_best_of_k"] == pytest.approx(0.0)
    assert (r["noise_config"], r["noise_n"]) == ("family_b", 10)
    assert r["noise_flip"] == pytest.approx(0.2)


def test_headroom_without_a_perturbed_run_has_no_noise_floor(tmp_path):
    eps = [({}, *_fixed(s, "success" if s % 2 else "collision")) for s in range(4)]
    eps += [({}, *_fixed(s, "success", max_depth=1.5)) for s in range(4)]
    r = paired.headroom(analysis.load([write_run(tmp_path / "q", eps)])).iloc[0]
    assert r["noise_n"] == 0 and math.isnan(r["noise_flip"])
    assert r["gain_best_of_k"] == pytest.approx(0.0)


def test_greedy_snapshot_episodes_are_not_the_trained_tuner(tmp_path):
    import dataclasses

    eps = []
    for seed, (dv, final, snap) in enumerate(["SSC", "CSC", "CCS"]):
        for tuner, o, model in (("fixed", dv, ""), ("dqn_2d_scratch", final, "/r/models/dqn_2d_scratch/model.pt"),
                                ("dqn_2d_scratch", snap, "/r/models/dqn_2d_scratch/snapshots/model_r000100.pt")):  # fmt: skip
            spec, result = make_episode(seed=seed, outcome="success" if o == "S" else "collision", tuner=tuner)
            spec = dataclasses.replace(spec, tuner=dataclasses.replace(spec.tuner, model=model))
            eps.append(({}, spec, result))
    ev = metrics.evaluation_rows(analysis.load([write_run(tmp_path / "g", eps)]))
    assert len(ev) == 6  # the snapshot's three episodes are left out
    r = paired.paired_vs_dv(ev).iloc[0]
    assert (r["n_pairs"], r["tuner_only"], r["dv_only"]) == (3, 1, 0)  # seed 1 only


# Best fixed setting: maze, non-uniform, levels 0 / 0.5 / 1.0, seeds 0-9; successful
# seeds per tuner and level (everything else a collision):
#                 kind    params         0      0.5      1.0        pooled
#   fixed         fixed   (DV)           0-9    0-5      0-1        18 / 30
#   static_7d     fixed   d_LA 1.5       0-9    0-3      0-4        19 / 30
#   dqn_7d_mode   fixed   f_GP 0.5       0-9    0-4      0-2        18 / 30
#   dqn_7d        dqn                    0-9    0-7      0,1,5-8    24 / 30
#   oracle        oracle                 0-9    0-5      0-4        20 / 30
# Best per cell: level 0 a three-way tie (to DV), 0.5 DV, 1.0 static_7d; pooled static_7d.
BEST_FIXED = {
    ("fixed", None, ()): ("0123456789", "012345", "01"),
    ("static_7d", "fixed", (("max_depth", 1.5),)): ("0123456789", "0123", "01234"),
    ("dqn_7d_mode", "fixed", (("planner_frequency", 0.5),)): ("0123456789", "01234", "012"),
    ("dqn_7d", None, ()): ("0123456789", "01234567", "015678"),
    ("oracle", None, ()): ("0123456789", "012345", "01234"),
}


def _best_fixed_ev(tmp_path, table=BEST_FIXED):
    eps = []
    for (tuner, kind, params), per_level in table.items():
        for level, ok in zip((0.0, 0.5, 1.0), per_level, strict=True):
            for seed in range(10):
                spec, result = make_episode(
                    fraction=level, tuner=tuner, kind=kind, params=dict(params), seed=seed,
                    placement="nonuniform", outcome="success" if str(seed) in ok else "collision",
                )  # fmt: skip
                eps.append(({"tuner": tuner}, spec, result))
    return metrics.evaluation_rows(analysis.load([write_run(tmp_path / "best", eps)]))


def test_paired_vs_best_fixed_by_hand(tmp_path):
    t = paired.paired_vs_best_fixed(_best_fixed_ev(tmp_path))
    assert t.attrs["settings"] == ["fixed", "static_7d", "dqn_7d_mode"]
    assert set(t["tuner"]) == {"dqn_7d", "oracle"}  # fixed settings are references only
    r = t[t["tuner"] == "dqn_7d"].set_index("level")
    assert list(r.index) == ["non-uniform, 0 %", "non-uniform, 50 %", "non-uniform, 100 %", "all"]
    assert list(r["reference"]) == ["fixed", "fixed", "static_7d", "static_7d"]  # tie to DV
    assert (r.iloc[0]["tuner_only"], r.iloc[0]["reference_only"], r.iloc[0]["diff"]) == (0, 0, 0.0)
    half = r.loc["non-uniform, 50 %"]  # DV 0-5 vs 0-7: seeds 6, 7 only the tuner
    assert (half["n_pairs"], half["tuner_only"], half["reference_only"]) == (10, 2, 0)
    assert half["diff"] == pytest.approx(0.2) and half["p_mcnemar"] == pytest.approx(0.5)
    full = r.loc["non-uniform, 100 %"]  # static_7d 0-4 vs 0,1,5-8: 5-8 vs 2-4
    assert (full["tuner_only"], full["reference_only"]) == (4, 3)
    assert full["sr_reference_cell"] == pytest.approx(0.5) and full["diff"] == pytest.approx(0.1)
    assert full["p_mcnemar"] == pytest.approx(1.0)
    pooled = r.loc["all"]  # static_7d over all 30: b = 4 + 4, c = 3
    assert (pooled["n_pairs"], pooled["tuner_only"], pooled["reference_only"]) == (30, 8, 3)
    assert pooled["sr_reference_cell"] == pytest.approx(19 / 30)
    assert pooled["sr_tuner"] == pytest.approx(24 / 30)
    assert pooled["diff"] == pytest.approx(5 / 30)
    assert pooled["p_mcnemar"] == pytest.approx(2 * (165 + 55 + 11 + 1) / 2048)
    assert pooled["diff_lo"] < pooled["diff"] < pooled["diff_hi"]
    oracle = t[(t["tuner"] == "oracle") & (t["level"] == "non-uniform, 100 %")].iloc[0]
    assert oracle["reference"] == "static_7d" and oracle["diff"] == 0.0  # the same seeds
    assert list(t.columns) == list(paired.REFERENCE_COLUMNS)


def test_best_fixed_ties_go_to_dv_then_to_the_style_order(tmp_path):
    # static_7d and dqn_7d_mode both 0-4 at 1.0: the first in the tuner order wins.
    table = dict(BEST_FIXED)
    table[("dqn_7d_mode", "fixed", (("planner_frequency", 0.5),))] = ("0123456789", "01234", "01234")
    t = paired.paired_vs_best_fixed(_best_fixed_ev(tmp_path, table))
    r = t[t["tuner"] == "dqn_7d"].set_index("level")["reference"]
    assert (r["non-uniform, 0 %"], r["non-uniform, 100 %"]) == ("fixed", "static_7d")


def test_best_fixed_is_dv_when_dv_is_the_only_fixed_setting(eval_run):
    ev = metrics.evaluation_rows(analysis.load([eval_run]))
    t = paired.paired_vs_best_fixed(ev)
    assert t.attrs["settings"] == ["fixed"] and set(t["reference"]) == {"fixed"}
    dv = paired.paired_vs_dv(ev)
    cols = ["scene", "level", "tuner", "n_pairs", "diff", "diff_lo", "diff_hi", "p_mcnemar"]
    assert t[cols].equals(dv[cols])
    assert list(t["reference_only"]) == list(dv["dv_only"])


def test_a_preset_holding_the_defaults_is_not_dv(tmp_path):
    # static_2d found DV's values: compared with DV as a setting of its own, not merged.
    eps = []
    for tuner, kind, ok in (("fixed", None, "01"), ("static_2d", "fixed", "012"), ("dqn_7d", None, "0")):
        for seed in range(4):
            spec, result = make_episode(tuner=tuner, kind=kind, seed=seed,
                                        outcome="success" if str(seed) in ok else "collision")  # fmt: skip
            eps.append(({"tuner": tuner}, spec, result))
    ev = metrics.evaluation_rows(analysis.load([write_run(tmp_path / "dv", eps)]))
    d = paired.problem_rows(ev)
    assert set(d.loc[paired.dv_mask(d), "tuner"]) == {"fixed"}
    r = paired.paired_vs_dv(ev).set_index("tuner")
    assert (r.loc["static_2d", "tuner_only"], r.loc["static_2d", "dv_only"]) == (1, 0)
    b = paired.paired_vs_best_fixed(ev).iloc[0]
    assert (b["tuner"], b["reference"], b["reference_only"]) == ("dqn_7d", "static_2d", 2)


def test_paired_vs_best_fixed_needs_a_fixed_setting_and_a_tuner(tmp_path):
    ev = _best_fixed_ev(tmp_path)
    with pytest.raises(ValueError, match="no tuner other than the fixed settings"):
        paired.paired_vs_best_fixed(ev[ev["tuner_kind"] == "fixed"])
    with pytest.raises(ValueError, match="no fixed setting"):
        paired.paired_vs_best_fixed(ev[ev["tuner_kind"] != "fixed"])
