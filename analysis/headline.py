"""The study's headline beside the paper's: mean SR and mean dSR over worlds for
egoTEB (DV), the 2D and the 7D NavTuner, and Table II (same vs different maze
walls), each with its uncertainty and a paired test against DV.

Paper numbers (REFERENCE section 7): mean SR 85.2 % -> 96.3 % (7D), mean dSR
19.5 % -> 3.5 % (7D), 6 % for the 2D NavTuner; its 2D NavTuner is the 2D-DQN
trained from scratch for 4000 rollouts (our dqn_2d_long), falling back here to
dqn_2d_scratch when that was not run.

Uncertainty: a paired bootstrap over the seeds of each (scene, level) cell,
every system resampled on the same problems, for the means over scenes of SR
and dSR and their differences from DV; the exact McNemar test on all pooled
pairs for the SR difference. A resampled max - min over levels is biased up
(noise alone widens it, much so on few seeds), so neither the percentile
interval nor the basic one (2 x estimate - the percentiles) is right alone:
dSR intervals are the union of the two, which holds the estimate and errs wide
(dSR's own clipped at 0); SR intervals are percentile ones. The dSR p-value is
the share of resampled differences, centred on their mean, at least as far
from 0 as the estimate.
"""

from __future__ import annotations

import math

import numpy as np
import pandas as pd

from analysis import metrics, paired, style, tables
from navtuner_cli.stats import wilson_interval

PAPER_SCENES = 5  # maze (two wall layouts), campus, sector, office: the paper's means
PAPER_HEADLINE = {  # system -> (mean SR %, mean dSR %); None: not stated in the text
    "egoTEB (DV)": (85.2, 19.5),
    "2D NavTuner": (None, 6.0),
    "7D NavTuner": (96.3, 3.5),
}
SYSTEMS = (  # (label, tuner presets in order of preference)
    ("egoTEB (DV)", ("fixed",)),
    ("2D NavTuner", ("dqn_2d_long", "dqn_2d_scratch")),
    ("7D NavTuner", ("dqn_7d",)),
)
# Table II of the paper (maze, 200 obstacles, tuners of d_LA only), SR % same / different walls.
PAPER_TABLE2 = {
    "fixed": (67, 68), "oracle": (78, 75),
    "classifier_linear": (70, 69), "classifier_mlp": (73, 71), "classifier_cnn": (74, 74),
    "regressor_linear": (69, 69), "regressor_mlp": (72, 71), "regressor_cnn": (75, 73),
    "dqn_2d_scratch": (81, 80), "dqn_2d_warm": (80, 80),
}  # fmt: skip
BOOT = 2000
Z_LEVEL = 0.95


def _systems(d: pd.DataFrame) -> list[tuple[str, str]]:
    present = set(d["tuner"].unique())
    out = []
    for label, names in SYSTEMS:
        name = next((n for n in names if n in present), None)
        if name is not None:
            out.append((label, name))
    return out


def _cells(d: pd.DataFrame, names: list[str]):
    """Per (scene, fraction): a (systems x problems) success matrix over the problems
    every system ran (the DV rows being the fixed tuner at its defaults)."""
    key = paired.KEY
    series = []
    for name in names:
        rows = d[paired.dv_mask(d)] if name == "fixed" else d[d["tuner"] == name]
        series.append(rows.drop_duplicates(key).set_index(key)["success"])
    common = series[0].index
    for s in series[1:]:
        common = common.intersection(s.index)
    if common.empty:
        return {}
    mat = np.stack([s.loc[common].to_numpy(bool) for s in series])
    idx = common.to_frame(index=False)
    cells = {}
    for (scene, fraction), g in idx.groupby(["scene", "fraction"], sort=False):
        cells[(scene, float(fraction))] = mat[:, g.index.to_numpy()]
    return cells


def _summaries(srs: dict, scenes: list[str]) -> tuple[np.ndarray, np.ndarray]:
    """Mean over scenes of (mean SR over levels) and of (max - min SR over levels);
    `srs[(scene, fraction)]` is (..., systems). A scene with one level (an unfinished
    evaluation) has no spread: it counts in the mean SR only, as in metrics.delta_sr."""
    mean_sr, dsr = [], []
    for scene in scenes:
        levels = np.stack([v for (s, _), v in srs.items() if s == scene], axis=-1)
        mean_sr.append(levels.mean(axis=-1))
        if levels.shape[-1] > 1:
            dsr.append(levels.max(axis=-1) - levels.min(axis=-1))
    spread = np.mean(dsr, axis=0) if dsr else np.full_like(mean_sr[0], np.nan)
    return np.mean(mean_sr, axis=0), spread


def headline(ev: pd.DataFrame, boot: int = BOOT, seed: int = 0) -> pd.DataFrame | None:
    """One row per system present: mean SR and dSR over scenes (%) with bootstrap
    intervals, the paper's numbers, and the paired differences from DV; None when
    the data has no DV and NavTuner on shared problems."""
    d = paired.problem_rows(ev)
    if d.empty:
        return None
    systems = _systems(d)
    if len(systems) < 2 or systems[0][1] != "fixed":
        return None
    names = [n for _, n in systems]
    cells = _cells(d, names)
    if not cells:
        return None
    scenes = metrics.scene_order({s for s, _ in cells})
    point = {k: v.mean(axis=1) for k, v in cells.items()}
    sr, dsr = _summaries(point, scenes)
    rng = np.random.default_rng(seed)
    boots = {}
    for k, v in cells.items():
        n = v.shape[1]
        idx = rng.integers(0, n, size=(boot, n))
        boots[k] = v[:, idx].mean(axis=2).T  # (boot, systems)
    b_sr, b_dsr = _summaries(boots, scenes)  # (boot, systems)
    lo, hi = 100 * (1 - Z_LEVEL) / 2, 100 * (1 + Z_LEVEL) / 2

    def basic(point: float, samples: np.ndarray, floor: float | None = None) -> tuple[float, float]:
        """Union of the percentile and the basic bootstrap interval."""
        q_lo, q_hi = np.percentile(samples, lo), np.percentile(samples, hi)
        a, b = min(q_lo, 2 * point - q_hi), max(q_hi, 2 * point - q_lo)
        return (max(a, floor), max(b, floor)) if floor is not None else (a, b)

    pooled = np.concatenate(list(cells.values()), axis=1)
    # dSR needs two levels in a scene (scenes run at one level count in the SR mean only);
    # the paper's numbers are means over its five scenes, beside which a mean over fewer
    # is not the same quantity.
    levels = {sc: sum(1 for s, _ in cells if s == sc) for sc in scenes}
    has_dsr = max(levels.values()) >= 2
    like_paper = len(scenes) == PAPER_SCENES
    rows = []
    for j, (label, name) in enumerate(systems):
        paper_sr, paper_dsr = PAPER_HEADLINE[label] if like_paper else (None, None)
        row = {
            "system": label,
            "tuner": name,
            "scenes": len(scenes),
            "n_pairs": pooled.shape[1],
            "SR (%)": 100 * sr[j],
            "SR lo": 100 * np.percentile(b_sr[:, j], lo),
            "SR hi": 100 * np.percentile(b_sr[:, j], hi),
            "paper SR (%)": paper_sr,
            "dSR (%)": 100 * dsr[j],
            "dSR lo": 100 * basic(dsr[j], b_dsr[:, j], 0.0)[0],
            "dSR hi": 100 * basic(dsr[j], b_dsr[:, j], 0.0)[1],
            "paper dSR (%)": paper_dsr,
        }
        if j:
            c = paired.compare(pooled[j], pooled[0])
            dd = b_dsr[:, j] - b_dsr[:, 0]
            d_point = dsr[j] - dsr[0]
            d_lo, d_hi = basic(d_point, dd)
            row.update({
                "SR - DV": 100 * (sr[j] - sr[0]),
                "SR - DV lo": 100 * np.percentile(b_sr[:, j] - b_sr[:, 0], lo),
                "SR - DV hi": 100 * np.percentile(b_sr[:, j] - b_sr[:, 0], hi),
                "p McNemar": c["p_mcnemar"],
                "dSR - DV": 100 * d_point,
                "dSR - DV lo": 100 * d_lo,
                "dSR - DV hi": 100 * d_hi,
                "p dSR (bootstrap)": float(np.mean(np.abs(dd - dd.mean()) >= abs(d_point) - 1e-12)),
            })  # fmt: skip
        if not has_dsr:
            for col in ("dSR (%)", "dSR lo", "dSR hi", "dSR - DV", "dSR - DV lo", "dSR - DV hi",
                        "p dSR (bootstrap)"):  # fmt: skip
                if col in row:
                    row[col] = math.nan
        rows.append(row)
    out = pd.DataFrame(rows)
    out.attrs.update(has_dsr=has_dsr, like_paper=like_paper)
    return out


def table2_paired(ev: pd.DataFrame, world: str = "maze", fraction: float | None = None):
    """Table II long form: per wall group (same = layout 0, different = others) and
    tuner, SR with its 95 % Wilson interval, the paper's SR, and the paired
    difference from DV with its interval and exact McNemar p; None without both groups."""
    got = tables.wall_groups(ev, world, fraction)
    if got is None:
        return None
    d, fraction = got
    d = paired.problem_rows(d)
    key = paired.KEY
    rows = []
    for walls in ("same", "different"):
        g = d[d["walls"] == walls]
        dv = g[paired.dv_mask(g)].drop_duplicates(key).set_index(key)["success"]
        for tuner in style.tuner_order(g["tuner"].unique()):
            t = (
                g[paired.dv_mask(g)]
                if tuner == "fixed"
                else g[(g["tuner"] == tuner) & ~paired.dv_mask(g)]
            )
            t = t.drop_duplicates(key).set_index(key)["success"]
            if t.empty:
                continue
            k, n = int(t.sum()), len(t)
            w_lo, w_hi = wilson_interval(k, n)
            paper_sr = PAPER_TABLE2.get(tuner, (None, None))[0 if walls == "same" else 1]
            row = {"walls": walls, "tuner": tuner, "n": n, "SR (%)": 100 * k / n,
                   "SR lo": 100 * w_lo, "SR hi": 100 * w_hi, "paper SR (%)": paper_sr}  # fmt: skip
            both = t.index.intersection(dv.index)
            if tuner != "fixed" and len(both):
                c = paired.compare(t.loc[both], dv.loc[both])
                row.update({"n_pairs": c["n_pairs"], "SR - DV": 100 * c["diff"],
                            "SR - DV lo": 100 * c["diff_lo"], "SR - DV hi": 100 * c["diff_hi"],
                            "p McNemar": c["p_mcnemar"]})  # fmt: skip
            rows.append(row)
    out = pd.DataFrame(rows)
    out.attrs["fraction"] = fraction
    return out
