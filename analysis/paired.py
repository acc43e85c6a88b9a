"""Paired comparisons on shared seeds, and the headroom of per-episode choice.

Every tuner of a sweep runs the same navigation problems (world, layout,
obstacle level, spacing, seed: `metrics.SCENARIO`), so two tuners are compared
on the problems both finished, pair by pair:

- a = both succeed, b = only the tuner, c = only the reference, d = neither;
- diff = SR(tuner) - SR(reference) = (b - c) / n;
- the 95 % interval of diff is Bonett and Price's (2012) adjusted Wald
  interval for paired proportions (one pseudo-pair added to b and to c), which
  keeps to [-1, 1], covers close to 95 % already at ~50 pairs, and does not
  collapse to a point when b = c = 0;
- p is the exact (binomial) McNemar test: b ~ Binomial(b + c, 1/2), two-sided;
- mdd is the smallest |diff| the cell could detect: two-sided alpha 0.05 and
  80 % power at the cell's own discordance rate (b + c) / n (Connor 1987's
  sample size, solved for the difference). A "no difference" with an mdd of
  20 points says little; one with 3 points says much.

`headroom` asks how much choosing per episode could gain: for K fixed
configurations run on the same problems, the hindsight best-of-K success rate
(a problem counts if any configuration solved it) beside DV and the best single
configuration. It is an upper bound for a chooser among those K, not a
prediction of what a learned tuner reaches; beside it stands its noise floor,
the share of outcomes that flip when one configuration runs the same problems
with its start moved by a tiny amount (`world.start_jitter=0.0001`): best-of-K
gains at that level are what chance alone gives.
"""

from __future__ import annotations

import math

import numpy as np
import pandas as pd
from scipy import stats

from analysis import metrics, style
from navtuner_cli import params as P

Z95 = metrics.Z95
POWER = 0.8
CELL = ("scene", "placement", "rho", "fraction")  # with the seed: one navigation problem
PAIRED_COLUMNS = (
    "scene", "level", "tuner", "n_pairs", "sr_tuner", "sr_dv", "diff", "diff_lo", "diff_hi",
    "p_mcnemar", "mdd", "tuner_only", "dv_only",
)  # fmt: skip


def mcnemar_exact(b: int, c: int) -> float:
    """Two-sided exact McNemar p-value from the discordant counts."""
    b, c = int(b), int(c)
    if b + c == 0:
        return 1.0
    return float(stats.binomtest(b, b + c, 0.5).pvalue)


def paired_interval(a: int, b: int, c: int, d: int, z: float = Z95) -> tuple[float, float]:
    """Bonett-Price interval for p1 - p2, p1 = (a + b) / n, p2 = (a + c) / n:
    a Wald interval on the discordant shares with one pseudo-pair added to each."""
    n = a + b + c + d
    if n == 0:
        return math.nan, math.nan
    pb, pc = (b + 1) / (n + 2), (c + 1) / (n + 2)
    diff = pb - pc
    half = z * math.sqrt(max(pb + pc - diff * diff, 0.0) / (n + 2))
    return max(diff - half, -1.0), min(diff + half, 1.0)


def detectable_difference(
    n: int, discordant: float, alpha: float = 0.05, power: float = POWER
) -> float:
    """Smallest |p1 - p2| a McNemar test on `n` pairs detects with `power`, when a
    fraction `discordant` of the pairs disagree (Connor 1987:
    n = (z_a sqrt(psi) + z_b sqrt(psi - d^2))^2 / d^2, solved for d)."""
    if n <= 0 or not discordant > 0:
        return math.nan
    psi = min(float(discordant), 1.0)
    za, zb = stats.norm.ppf(1 - alpha / 2), stats.norm.ppf(power)

    def needed(d):
        return (za * math.sqrt(psi) + zb * math.sqrt(max(psi - d * d, 0.0))) ** 2 / (d * d)

    # |p1 - p2| = |b - c| / n cannot exceed the discordant share (b + c) / n.
    lo, hi = 1e-6, psi
    if needed(hi) > n:  # not even the largest difference this discordance allows
        return math.nan
    for _ in range(60):
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if needed(mid) > n else (lo, mid)
    return hi


def compare(x: np.ndarray, y: np.ndarray) -> dict:
    """Paired statistics of success arrays `x` (tuner) and `y` (reference)."""
    x, y = np.asarray(x, bool), np.asarray(y, bool)
    a, b = int(np.sum(x & y)), int(np.sum(x & ~y))
    c, d = int(np.sum(~x & y)), int(np.sum(~x & ~y))
    n = a + b + c + d
    lo, hi = paired_interval(a, b, c, d)
    return {
        "n_pairs": n,
        "sr_tuner": (a + b) / n if n else math.nan,
        "sr_dv": (a + c) / n if n else math.nan,
        "diff": (b - c) / n if n else math.nan,
        "diff_lo": lo,
        "diff_hi": hi,
        "p_mcnemar": mcnemar_exact(b, c),
        "mdd": detectable_difference(n, (b + c) / n) if n else math.nan,
        "tuner_only": b,
        "dv_only": c,
    }


def level_label(placement, rho, fraction) -> str:
    """'non-uniform, 100 %' or 'rho 0.75, 100 %'."""
    pct = f"{100 * float(fraction):.0f} %"
    if placement == "uniform":
        return f"rho {float(rho):g}, {pct}"
    return f"{str(placement).replace('nonuniform', 'non-uniform')}, {pct}"


def problem_rows(ev: pd.DataFrame) -> pd.DataFrame:
    """A copy of `ev` with the columns that tell problems apart and score them: rho
    (NaN unless uniform), success and the level label."""
    d = ev.copy()
    # rho only tells problems apart under uniform placement.
    d["rho"] = np.where(d["placement"] == "uniform", d["rho"].astype(float), np.nan)
    index = d["world_index"] if "world_index" in d else pd.Series(0, index=d.index)
    d["world_index"] = pd.to_numeric(index, errors="coerce").fillna(0).astype(int)
    d["success"] = metrics.is_success(d).to_numpy()
    d["level"] = [
        level_label(p, r, f)
        for p, r, f in zip(d["placement"], d["rho"], d["fraction"], strict=True)
    ]
    return d


def dv_mask(d: pd.DataFrame) -> pd.Series:
    """The rows of the DV baseline: the package's fixed preset at the default values.
    A fixed preset of another name that holds the defaults too (a static search whose
    best setting is DV) is a setting of its own, compared with DV like any other."""
    fixed = (d["tuner_kind"] == "fixed") & (d["tuner"] == metrics.FIXED_PRESET)
    return fixed & metrics.defaults_mask(d)


# One navigation problem: its cell, the world's index (BARN's worlds share their seeds;
# 0 elsewhere) and the seed.
KEY = [*CELL, "world_index", "seed"]


def outcomes(rows: pd.DataFrame) -> pd.DataFrame:
    """`problem_rows` rows as one record per problem (indexed by KEY: a problem run
    twice counts once, by its first record): its success and level."""
    return rows.drop_duplicates(KEY).set_index(KEY)[["success", "level"]]


def pair_up(tuner: pd.DataFrame, reference: pd.DataFrame) -> pd.DataFrame:
    """The problems both `outcomes` frames hold, one row each: KEY columns, level,
    x (the tuner succeeded) and y (the reference succeeded)."""
    both = tuner.index.intersection(reference.index)
    return pd.DataFrame({
        "level": tuner.loc[both, "level"].to_numpy(),
        "x": tuner.loc[both, "success"].to_numpy(bool),
        "y": reference.loc[both, "success"].to_numpy(bool),
    }, index=both).reset_index()  # fmt: skip


def compare_cells(
    pairs: pd.DataFrame, levels: bool = True, pooled: bool = True, **labels
) -> list[dict]:
    """`compare` rows of `pair_up` pairs: per (scene, level) if `levels`, and pooled per
    scene (level 'all') if `pooled` and the scene has several levels; each row starts
    with scene, level and `labels`."""
    rows = []
    for scene, s in pairs.groupby("scene", sort=False):
        if levels:
            for level, c in s.groupby("level", sort=False):
                rows.append({"scene": scene, "level": level, **labels, **compare(c["x"], c["y"])})
        if pooled and s["level"].nunique() > 1:
            rows.append({"scene": scene, "level": "all", **labels, **compare(s["x"], s["y"])})
    return rows


def ordered_rows(rows: list[dict], columns) -> pd.DataFrame:
    """`rows` as a frame of `columns`, by scene, level ('all' last) and tuner."""
    out = pd.DataFrame(rows, columns=list(columns))
    order = {s: i for i, s in enumerate(metrics.scene_order(out["scene"]))}
    tuners = {t: i for i, t in enumerate(style.tuner_order(out["tuner"]))}
    out["_s"] = out["scene"].map(order)
    out["_l"] = out["level"].map(_level_rank)
    out["_t"] = out["tuner"].map(tuners)
    out = out.sort_values(["_s", "_l", "_t"], kind="stable")
    return out.drop(columns=["_s", "_l", "_t"]).reset_index(drop=True)


def paired_vs_dv(ev: pd.DataFrame) -> pd.DataFrame:
    """Every tuner against DV, per cell and pooled per scene (level 'all').

    `ev` is `metrics.evaluation_rows` output (DV and the tuners, one row per
    finished episode). Pairs are the problems both ran; a problem run twice by
    one tuner (several runs loaded) counts once, by its first record.
    """
    d = problem_rows(ev)
    if d.empty or not dv_mask(d).any():
        raise ValueError("no DV (fixed defaults) episodes to pair with")
    dv = outcomes(d[dv_mask(d)])
    others = d[~dv_mask(d)]
    if others.empty:
        raise ValueError("no tuner other than DV to compare")
    rows = []
    for tuner, g in others.groupby("tuner", sort=False):
        rows += compare_cells(pair_up(outcomes(g), dv), tuner=tuner)
    if not rows:
        raise ValueError("no tuner shares seeds with DV")
    return ordered_rows(rows, PAIRED_COLUMNS)


# --- against the best fixed setting -----------------------------------------------------------

REFERENCE_COLUMNS = (
    "scene", "level", "tuner", "reference", "sr_reference_cell", "n_pairs", "sr_tuner",
    "sr_reference", "diff", "diff_lo", "diff_hi", "p_mcnemar", "mdd", "tuner_only",
    "reference_only",
)  # fmt: skip


def fixed_settings(d: pd.DataFrame) -> dict[str, pd.DataFrame]:
    """{name: `outcomes`} of every fixed setting in `problem_rows` frame `d`: DV
    (`dv_mask`, under the name "fixed") and every other fixed-kind tuner (a study's
    static_* and *_mode presets) under its own name."""
    out = {}
    if dv_mask(d).any():
        out[metrics.FIXED_PRESET] = outcomes(d[dv_mask(d)])
    others = d[(d["tuner_kind"] == "fixed") & (d["tuner"] != metrics.FIXED_PRESET)]
    for name, g in others.groupby("tuner", sort=False):
        out[str(name)] = outcomes(g)
    return out


def best_setting(settings: dict[str, pd.DataFrame], where=None) -> tuple[str, float] | None:
    """(name, SR) of the setting with the highest success rate over its own problems
    (those `where(frame)` selects, all if None); a tie goes to DV, then to the first in
    `style.tuner_order`. None if no setting ran a selected problem."""
    best = None
    for name in _dv_first(settings):
        o = settings[name]
        ok = o["success"] if where is None else o.loc[where(o), "success"]
        if len(ok) and (best is None or ok.mean() > best[1] + 1e-12):
            best = (name, float(ok.mean()))
    return best


def _dv_first(settings) -> list[str]:
    names = style.tuner_order(settings)
    return sorted(names, key=lambda n: n != metrics.FIXED_PRESET)


def in_scene(scene: str, level: str | None = None):
    """A selector of the `outcomes` rows of `scene` (and of `level` if given)."""

    def where(o: pd.DataFrame):
        mask = o.index.get_level_values("scene") == scene
        return mask & (o["level"].to_numpy() == level) if level is not None else mask

    return where


def paired_vs_best_fixed(ev: pd.DataFrame) -> pd.DataFrame:
    """Every tuner that is not a fixed setting against the best fixed setting, on
    shared problems.

    Per (scene, level) the reference is the fixed setting (DV or a fixed-kind preset,
    `fixed_settings`) with the highest SR in that cell; the pooled row of a scene
    (level 'all') pairs with the one fixed setting with the highest SR over the
    scene's levels (`best_setting`). Columns as `paired_vs_dv`'s, with the reference
    named, its SR over all its problems of the cell (`sr_reference_cell`, what chose
    it) and over the pairs (`sr_reference`). `attrs["settings"]`: the fixed settings
    considered.
    """
    d = problem_rows(ev)
    settings = fixed_settings(d) if len(d) else {}
    if not settings:
        raise ValueError("no fixed setting (DV or a fixed preset) to pair with")
    others = d[d["tuner_kind"] != "fixed"]
    if others.empty:
        raise ValueError("no tuner other than the fixed settings to compare")
    rows = []
    for tuner, g in others.groupby("tuner", sort=False):
        for scene, s in g.groupby("scene", sort=False):
            levels = list(dict.fromkeys(s["level"]))
            cells = [(level, in_scene(scene, level)) for level in levels]
            if len(levels) > 1:
                cells.append(("all", in_scene(scene)))
            mine = outcomes(s)
            for level, where in cells:
                best = best_setting(settings, where)
                if best is None:
                    continue
                ref = settings[best[0]]
                pairs = pair_up(mine[where(mine)], ref[where(ref)])
                if pairs.empty:
                    continue
                rows.append({"scene": scene, "level": level, "tuner": tuner, "reference": best[0],
                             "sr_reference_cell": best[1], **_as_reference(compare(pairs["x"], pairs["y"]))})  # fmt: skip
    if not rows:
        raise ValueError("no tuner shares seeds with a fixed setting")
    out = ordered_rows(rows, REFERENCE_COLUMNS)
    out.attrs["settings"] = _dv_first(settings)
    return out


def _as_reference(row: dict) -> dict:
    """`compare`'s row with its reference columns named for any reference."""
    names = {"sr_dv": "sr_reference", "dv_only": "reference_only"}
    return {names.get(k, k): v for k, v in row.items()}


def _level_rank(level: str) -> tuple:
    """Levels by placement, spacing and obstacle share; 'all' last."""
    if level == "all":
        return (1, "", 0.0, 0.0)
    head, _, pct = level.rpartition(", ")
    rho = float(head.split()[1]) if head.startswith("rho ") else 0.0
    return (0, head.split()[0], rho, float(pct.rstrip(" %")))


def _config_label(row) -> str:
    """Short name of a fixed configuration: the parameters off their defaults."""
    parts = [
        f"{P.SYMBOLS[n]} {row[f'param.{n}']:g}"
        for n in P.NAMES
        if not np.isclose(float(row[f"param.{n}"]), float(getattr(P.DEFAULTS, n)))
    ]
    return ", ".join(parts) if parts else "DV"


def _config_names(d: pd.DataFrame, pcols: list[str]) -> pd.Series:
    """A name per fixed configuration: a named preset's name (`family_mode_b`), the
    package's `fixed` preset as its parameters off their defaults ("DV" at none);
    a name that held several settings gets its parameters appended."""
    by_params = pd.Series([_config_label(r) for _, r in d[pcols].iterrows()], index=d.index)
    named = d["tuner"].fillna(metrics.FIXED_PRESET).astype(str)
    out = by_params.where(named == metrics.FIXED_PRESET, named)
    several = by_params.groupby(named).transform("nunique") > 1
    clash = several & (named != metrics.FIXED_PRESET)
    out[clash] = named[clash] + " (" + by_params[clash] + ")"
    return out


def _jitter(d: pd.DataFrame) -> pd.Series:
    """Each row's start perturbation (start_jitter m, yaw_jitter deg) as one label;
    results recorded before the perturbation existed ran without one."""
    cols = [pd.to_numeric(d.get(c, pd.Series(np.nan, index=d.index)), errors="coerce").fillna(0.0)
            for c in ("start_jitter", "yaw_jitter")]  # fmt: skip
    return pd.Series([f"{a:g} m, {b:g} deg" for a, b in zip(*cols, strict=True)], index=d.index)


def wide(g: pd.DataFrame) -> pd.DataFrame:
    """Success per problem (rows: seed) and configuration (columns), on the problems
    every configuration finished."""
    return (
        g.drop_duplicates([*KEY, "config"])
        .pivot_table(
            index=["world_index", "seed"], columns="config", values="success", aggfunc="first"
        )
        .dropna()
    )


def _noise_floor(ref: pd.DataFrame, perturbed: pd.DataFrame, prefer: str) -> dict:
    """The share of problems whose outcome flips when a configuration runs again with
    its start perturbed: of `prefer` if it ran perturbed, else of the configuration
    with the most shared problems."""
    empty = {"noise_config": "", "noise_n": 0, "noise_flip": math.nan}
    if perturbed.empty:
        return empty
    base, moved = wide(ref), wide(perturbed)
    best = None
    for config in moved.columns:
        if config not in base.columns:
            continue
        shared = base.index.intersection(moved.index)
        if shared.empty:
            continue
        flip = float((base.loc[shared, config] != moved.loc[shared, config]).mean())
        cand = {"noise_config": config, "noise_n": int(len(shared)), "noise_flip": flip}
        if config == prefer:
            return cand
        if best is None or cand["noise_n"] > best["noise_n"]:
            best = cand
    return best or empty


def fixed_rows(df: pd.DataFrame) -> pd.DataFrame:
    """The finished fixed-tuner episodes of `df` as `problem_rows`, with their scene,
    each one's configuration name (`config`) and start perturbation (`jitter`);
    ValueError when there are none."""
    d = metrics.finished(df)
    d = d[d["tuner_kind"] == "fixed"]
    if d.empty:
        raise ValueError("no fixed-tuner episodes")
    d = problem_rows(metrics.add_scene(d))
    d["config"] = _config_names(d, [f"param.{n}" for n in P.NAMES])
    d["jitter"] = _jitter(d)
    return d


def headroom(df: pd.DataFrame, min_configs: int = 2) -> pd.DataFrame:
    """Per cell with >= `min_configs` fixed configurations on common problems:
    K, n, DV's SR, the best single configuration and its SR, the hindsight
    best-of-K SR and its gain over the best single, the share of problems on which
    all K agree, and the noise floor.

    The noise floor is the share of outcomes that flip when one configuration runs
    the same problems again with its start perturbed (a run at another
    `world.start_jitter` / `yaw_jitter`, e.g. 0.1 mm): a best-of-K gain no larger
    than it could come from chance alone. Each cell's most common perturbation is
    the reference that K, best-of-K and the rates are measured at; runs at another
    one enter only the noise floor (of the best single configuration when it ran
    perturbed, else of the one with most shared problems)."""
    d = fixed_rows(df)
    rows = []
    for (scene, level), g in d.groupby(["scene", "level"], sort=False):
        reference = g["jitter"].value_counts().index[0]
        ref, perturbed = g[g["jitter"] == reference], g[g["jitter"] != reference]
        w = wide(ref)
        if w.shape[1] < min_configs or w.empty:
            continue
        sr = w.mean()
        best = sr.idxmax()
        best_of_k = float(w.to_numpy(bool).any(axis=1).mean())
        rows.append(
            {
                "scene": scene,
                "level": level,
                "configs": int(w.shape[1]),
                "n": int(len(w)),
                "sr_dv": float(sr["DV"]) if "DV" in sr else math.nan,
                "best_config": best,
                "sr_best_config": float(sr[best]),
                "sr_best_of_k": best_of_k,
                "gain_best_of_k": best_of_k - float(sr[best]),
                "all_agree": float((w.nunique(axis=1) == 1).mean()),
                **_noise_floor(ref, perturbed, best),
            }
        )
    if not rows:
        raise ValueError(f"no cell with {min_configs}+ fixed configurations on shared seeds")
    return pd.DataFrame(rows)


_POINT_COLUMN = ("sr", "diff", "mdd")  # rates and their differences: fractions in the code


def in_points(t: pd.DataFrame) -> pd.DataFrame:
    """`t` with every rate, difference and detectable difference (columns named sr*,
    diff*, mdd) in percentage points, as every table of the report shows them."""
    out = t.copy()
    for col in out.columns:
        if str(col).startswith(_POINT_COLUMN) and pd.api.types.is_numeric_dtype(out[col]):
            out[col] = 100 * out[col]
    return out
