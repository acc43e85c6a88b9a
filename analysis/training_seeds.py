"""How much a learned tuner's result depends on its training run: trainings of one
preset with different training seeds, evaluated on the same problems.

A group is a tuner X with its training-seed variants X_s<k> (k an integer), all in
the evaluation (dqn_7d, dqn_7d_s1, dqn_7d_s2). Per group and scope (one scene pooled
over its levels, or every scene pooled) each training gets its SR and its paired
difference from DV and from the best fixed setting (the pooled reference of
`paired.paired_vs_best_fixed`: the one fixed setting with the highest SR over the
scope), each with its Bonett-Price interval and exact McNemar p (`paired.compare`).

The "mean of k trainings" row averages the k per-training SRs and differences; its
interval is a t-interval over the k per-training differences (df = k - 1), so it
holds the training-to-training variation, conditional on these evaluation problems
(every training ran the same ones). With k = 3 it is wide by construction: the 97.5 %
point of t with 2 degrees of freedom is 4.30, against 1.96 for the normal.
"""

from __future__ import annotations

import math

import numpy as np
import pandas as pd
from scipy import stats

from analysis import metrics, paired, style

ALL_SCENES = "all scenes"
MEAN_ROW = "mean of {k} trainings"
COLUMNS = (
    "group", "scene", "tuner", "n_pairs", "sr", "diff_dv", "diff_dv_lo", "diff_dv_hi", "p_dv",
    "reference", "sr_reference", "diff_ref", "diff_ref_lo", "diff_ref_hi", "p_ref",
    "above_dv", "above_ref",
)  # fmt: skip
ALPHA = 0.05


def groups(names) -> dict[str, list[str]]:
    """{X: [X, X_s<k>, ... by k]} for every X present beside one or more X_s<k>;
    an X_s<k> without X, or X alone, forms no group."""
    names = {str(n) for n in names}
    found: dict[str, list[tuple[int, str]]] = {}
    for n in names:
        v = style.seed_variant(n)
        if v and v[0] in names:
            found.setdefault(v[0], []).append((v[1], n))
    return {base: [base, *[n for _, n in sorted(found[base])]] for base in style.tuner_order(found)}


def t_interval(values, level: float = 0.95) -> tuple[float, float]:
    """Student-t interval of the mean of `values` (df = len - 1); NaN below 2 values."""
    v = np.asarray(values, float)
    k = len(v)
    if k < 2:
        return math.nan, math.nan
    half = stats.t.ppf(0.5 + level / 2, k - 1) * v.std(ddof=1) / math.sqrt(k)
    return float(v.mean() - half), float(v.mean() + half)


def spread(ev: pd.DataFrame) -> pd.DataFrame:
    """One row per training of each group and scope, then the group's mean row
    (columns COLUMNS; rates and differences as fractions here, in points in the report). above_dv / above_ref: per
    training 'yes' if its difference is positive with p < ALPHA, else 'no'; in the
    mean row, how many of the k trainings are."""
    d = paired.problem_rows(ev)
    found = groups(d["tuner"].unique()) if len(d) else {}
    if not found:
        raise ValueError("no training-seed variants (tuners X and X_s<k>) in the evaluation")
    if not paired.dv_mask(d).any():
        raise ValueError("no DV (fixed defaults) episodes to pair with")
    settings = paired.fixed_settings(d)
    dv = settings[metrics.FIXED_PRESET]
    scenes = metrics.scene_order(d["scene"].unique())
    scopes = [(s, paired.in_scene(s)) for s in scenes]
    if len(scenes) > 1:
        scopes.append((ALL_SCENES, None))
    rows = []
    for base, members in found.items():
        mine = {t: paired.outcomes(d[d["tuner"] == t]) for t in members}
        for scope, where in scopes:
            best = paired.best_setting(settings, where)
            if best is None:
                continue
            ref = settings[best[0]]
            trainings = []
            for t in members:
                o = mine[t] if where is None else mine[t][where(mine[t])]
                vs_dv = paired.pair_up(o, dv)
                vs_ref = paired.pair_up(o, ref if where is None else ref[where(ref)])
                if vs_dv.empty or vs_ref.empty:
                    continue
                a, b = (
                    paired.compare(vs_dv["x"], vs_dv["y"]),
                    paired.compare(vs_ref["x"], vs_ref["y"]),
                )
                trainings.append({
                    "group": base, "scene": scope, "tuner": t, "n_pairs": a["n_pairs"],
                    "sr": a["sr_tuner"], "diff_dv": a["diff"], "diff_dv_lo": a["diff_lo"],
                    "diff_dv_hi": a["diff_hi"], "p_dv": a["p_mcnemar"], "reference": best[0],
                    "sr_reference": b["sr_dv"], "diff_ref": b["diff"], "diff_ref_lo": b["diff_lo"],
                    "diff_ref_hi": b["diff_hi"], "p_ref": b["p_mcnemar"],
                    "above_dv": _above(a), "above_ref": _above(b),
                })  # fmt: skip
            if len(trainings) < 2:  # one training in this scope: no spread to show
                continue
            rows += trainings + [_mean_row(base, scope, best[0], trainings)]
    if not rows:
        raise ValueError("no two trainings of a group share problems with DV")
    return pd.DataFrame(rows, columns=list(COLUMNS))


def _above(row: dict) -> str:
    return "yes" if row["diff"] > 0 and row["p_mcnemar"] < ALPHA else "no"


def _mean_row(base: str, scope: str, reference: str, trainings: list[dict]) -> dict:
    k = len(trainings)
    dv_lo, dv_hi = t_interval([r["diff_dv"] for r in trainings])
    ref_lo, ref_hi = t_interval([r["diff_ref"] for r in trainings])

    def mean(col):
        return float(np.mean([r[col] for r in trainings]))

    def count(col):
        return f"{sum(r[col] == 'yes' for r in trainings)} of {k}"

    return {
        "group": base, "scene": scope, "tuner": MEAN_ROW.format(k=k),
        "n_pairs": math.nan, "sr": mean("sr"),
        "diff_dv": mean("diff_dv"), "diff_dv_lo": dv_lo, "diff_dv_hi": dv_hi, "p_dv": math.nan,
        "reference": reference, "sr_reference": mean("sr_reference"),
        "diff_ref": mean("diff_ref"), "diff_ref_lo": ref_lo, "diff_ref_hi": ref_hi,
        "p_ref": math.nan, "above_dv": count("above_dv"), "above_ref": count("above_ref"),
    }  # fmt: skip
