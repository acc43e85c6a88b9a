"""Metrics of the study (REFERENCE section 7) on episode DataFrames from `analysis.load`.

Success rate with a 95 % Wilson interval, dSR across obstacle levels,
common-success filtering (the runs every method completed), and best-value
selection over single-parameter sweeps (REFERENCE section 5).

Error episodes (status 'error': the episode crashed, no result) are not
navigation failures: every metric here uses finished episodes only and the
report lists the errors separately.
"""

from __future__ import annotations

import numpy as np
import pandas as pd

from analysis import style
from navtuner_cli import params as P
from navtuner_cli.runfolder import SNAPSHOT_DIR
from navtuner_cli.stats import Z95, wilson_interval  # noqa: F401 - re-exported

# Columns that identify one navigation problem: the same start, goal and
# obstacles for every tuner (they are all derived from the spec seed).
SCENARIO = ("world", "layout", "fraction", "rho", "placement", "seed")

# The package's fixed preset (conf/tuner/fixed.yaml): off its defaults, a sweep point.
FIXED_PRESET = "fixed"


def finished(df: pd.DataFrame) -> pd.DataFrame:
    """Episodes that ran to an outcome (drops crashed episodes)."""
    return df[df["status"] == "done"] if "status" in df else df


def is_success(df: pd.DataFrame) -> pd.Series:
    return df["outcome"] == "success"


def cell_stats(df: pd.DataFrame, by) -> pd.DataFrame:
    """Per group: n, successes, sr (0..1) with Wilson bounds, and means over successes.

    path_length and time are means over the group's successful episodes (NaN
    without any); obstacles_placed is the mean over all its episodes.
    """
    by = [by] if isinstance(by, str) else list(by)
    d = finished(df).assign(_ok=lambda x: is_success(x).astype(int))
    ok = d[d["_ok"] == 1]
    g = d.groupby(by, dropna=False, sort=True)
    out = pd.DataFrame({"n": g.size(), "successes": g["_ok"].sum()})
    out["sr"] = out["successes"] / out["n"]
    out["sr_lo"], out["sr_hi"] = wilson_interval(out["successes"].to_numpy(), out["n"].to_numpy())
    gs = ok.groupby(by, dropna=False, sort=True)
    out["path_length"] = gs["path_length"].mean()
    out["time"] = gs["time"].mean()
    if "obstacles_placed" in d:
        out["obstacles_placed"] = g["obstacles_placed"].mean()
    return out.reset_index()


def delta_sr(stats: pd.DataFrame, by=("scene", "tuner"), over: str = "fraction") -> pd.DataFrame:
    """dSR = max SR - min SR across the `over` levels, per group of `by`.

    `stats` is a `cell_stats` table with one row per (by..., over). Groups with
    a single level get NaN: a difference needs two levels.
    """
    by = list(by)
    g = stats.groupby(by, sort=False)
    out = pd.DataFrame(
        {
            "levels": g[over].nunique(),
            "sr_max": g["sr"].max(),
            "sr_min": g["sr"].min(),
            "sr_mean": g["sr"].mean(),
        }
    )
    out["dsr"] = np.where(out["levels"] >= 2, out["sr_max"] - out["sr_min"], np.nan)
    return out.reset_index()


def common_success(df: pd.DataFrame, method: str = "tuner", within=("scene",), scenario=SCENARIO):
    """Successful episodes of the scenarios every method (of its `within` group) completed.

    The methods required are those present anywhere in the same `within`
    group (one figure panel): a scenario a method never ran, or crashed on,
    does not count as completed by all.
    """
    within = [c for c in within if c in df]
    scenario = [c for c in scenario if c in df]
    keys = list(dict.fromkeys(within + scenario))
    if not keys:
        raise ValueError("common_success needs scenario columns")
    required = df.groupby(within, dropna=False)[method].nunique() if within else None
    ok = finished(df)
    ok = ok[is_success(ok)]
    per = ok.groupby(keys, dropna=False)[method].nunique().rename("_done").reset_index()
    if within:
        per = per.merge(required.rename("_need").reset_index(), on=within, how="left")
    else:
        per["_need"] = df[method].nunique()
    full = per.loc[per["_done"] == per["_need"], keys]
    return ok.merge(full, on=keys, how="inner")


# --- rows for each analysis ------------------------------------------------------------------


def defaults_mask(df: pd.DataFrame) -> pd.Series:
    """Rows whose effective parameters are all the defaults (DV)."""
    mask = pd.Series(True, index=df.index)
    for name in P.NAMES:
        col = f"param.{name}"
        if col in df:
            mask &= np.isclose(df[col].astype(float), float(getattr(P.DEFAULTS, name)))
    return mask


def evaluation_rows(df: pd.DataFrame) -> pd.DataFrame:
    """Finished episodes of tuner comparisons, with a `scene` column (figure panel).

    Parameter-sweep episodes (an axis names a tunable parameter, or the package's
    fixed preset set off its defaults) belong to Table I and Fig. 4 only: they are
    not the "DV (egoTEB)" baseline. A fixed preset of its own name (a study's
    static_7d or dqn_7d_mode) is a setting compared beside the tuners. Episodes of a training's greedy snapshots
    (a model under a `snapshots/` folder) are learning-curve points, not the
    trained tuner. A world run on several layouts is split into one scene per
    layout. A tuner's runs with a perturbed start (`world.start_jitter` /
    `yaw_jitter`, the headroom's noise floor) are left out where the same tuner
    also ran unperturbed: they measure chance, not the tuner.
    """
    d = finished(df)
    d = d[~_perturbed_repeat(d)]
    if "tuner_model" in d:
        d = d[~d["tuner_model"].fillna("").str.contains(f"/{SNAPSHOT_DIR}/", regex=False)]
    if "swept" in d:
        d = d[d["swept"].isna()]
    if "tuner_kind" in d:
        d = d[(d["tuner_kind"] != "fixed") | (d["tuner"] != FIXED_PRESET) | defaults_mask(d)]
    return add_scene(d)


def _perturbed_repeat(d: pd.DataFrame) -> pd.Series:
    """Rows with a perturbed start of a tuner that also has unperturbed rows."""
    if d.empty or "tuner" not in d:
        return pd.Series(False, index=d.index)
    moved = pd.Series(False, index=d.index)
    for col in ("start_jitter", "yaw_jitter"):
        if col in d:
            moved |= pd.to_numeric(d[col], errors="coerce").fillna(0.0) != 0.0
    plain = (~moved).groupby(d["tuner"]).transform("any")
    return moved & plain


def add_scene(df: pd.DataFrame) -> pd.DataFrame:
    d = df.copy()
    if d.empty:
        d["scene"] = pd.Series(dtype=object)
        return d
    layouts = d.groupby("world")["layout"].nunique(dropna=True)
    multi = set(layouts[layouts > 1].index)

    def name(world, layout):
        if world in multi and pd.notna(layout):
            return f"{world}/layout{int(layout)}"
        return str(world)

    d["scene"] = [name(w, lay) for w, lay in zip(d["world"], d["layout"], strict=True)]
    return d


def scene_label(scene: str) -> str:
    world, _, layout = str(scene).partition("/")
    label = style.world_label(world)
    return f"{label} ({layout.replace('layout', 'layout ')})" if layout else label


def scene_short(scene: str) -> str:
    """One letter per world (M, C, S, O), plus the layout number for split worlds."""
    world, _, layout = str(scene).partition("/")
    return style.world_label(world)[:1].upper() + layout.replace("layout", "")


def scene_order(scenes) -> list[str]:
    scenes = {str(s) for s in scenes}
    worlds = style.world_order({s.partition("/")[0] for s in scenes})
    return [s for w in worlds for s in sorted(x for x in scenes if x.partition("/")[0] == w)]


def obstacle_levels(df: pd.DataFrame, within=("scene",)) -> pd.DataFrame:
    """Per (scene, fraction): the level's mean obstacles placed (the figures' x value).

    Dense requests may place fewer obstacles than asked, so x is what was
    placed, averaged over every tuner's episodes at that level.
    """
    d = finished(df)
    g = d.groupby([*within, "fraction"], dropna=False)
    out = g["obstacles_placed"].mean().rename("placed").reset_index()
    out["requested"] = g["obstacles_requested"].mean().to_numpy()
    return out


def sweep_rows(df: pd.DataFrame, param: str) -> pd.DataFrame:
    """Finished episodes of a single-parameter sweep of `param`.

    Preferred: episodes whose sweep axes name `param` and no other parameter.
    Without such axes (e.g. hand-assembled data), the fixed-tuner episodes
    where every other parameter takes its most common value, if `param` then
    takes at least two values.
    """
    if param not in P.NAMES:
        raise ValueError(f"unknown parameter {param!r}")
    d = finished(df)
    col = f"param.{param}"
    if "swept" in d and (d["swept"] == param).any():
        return d[d["swept"] == param]
    if "swept" in d and d["swept"].notna().any():
        d = d[d["swept"].isna()]
    if "tuner_kind" in d:
        d = d[d["tuner_kind"] == "fixed"]
    if d.empty or col not in d:
        return d.iloc[0:0]
    mask = pd.Series(True, index=d.index)
    for other in P.NAMES:
        c = f"param.{other}"
        if other != param and c in d and d[c].notna().any():
            mask &= d[c] == d[c].mode().iloc[0]
    out = d[mask]
    return out if out[col].nunique() > 1 else out.iloc[0:0]


def swept_parameters(df: pd.DataFrame) -> list[str]:
    """Parameters with single-parameter sweep data, in the parameter order."""
    return [p for p in P.NAMES if not sweep_rows(df, p).empty]


def value_stats(df: pd.DataFrame, param: str) -> pd.DataFrame:
    """Per (rho, value of `param`) over its sweep: n, successes, sr, PL and time over successes."""
    d = sweep_rows(df, param).rename(columns={f"param.{param}": "value"})
    if d.empty:
        cols = ["rho", "value", "n", "successes", "sr", "sr_lo", "sr_hi", "path_length", "time"]
        return pd.DataFrame(columns=cols)
    return cell_stats(d, ["rho", "value"]).drop(columns="obstacles_placed", errors="ignore")


def rank_values(stats: pd.DataFrame, worst: bool = False) -> pd.DataFrame:
    """`value_stats` rows ordered best first within each rho (worst first if `worst`).

    Best: highest SR; ties by shorter mean path length, then shorter mean time
    (both over successes; a value without successes ranks last), then the
    smaller value so the choice is deterministic. Worst is the mirror: lowest
    SR, then longer path, then longer time.
    """
    s = stats.copy()
    # SR is k/n; rounding makes equal rates from different n compare equal.
    s["_sr"] = s["sr"].round(12)
    sign = 1.0 if worst else -1.0
    s["_k1"] = sign * s["_sr"]
    big = np.inf
    pl = s["path_length"].astype(float)
    tm = s["time"].astype(float)
    if worst:
        s["_k2"] = -pl.fillna(big)
        s["_k3"] = -tm.fillna(big)
    else:
        s["_k2"] = pl.fillna(big)
        s["_k3"] = tm.fillna(big)
    s = s.sort_values(["rho", "_k1", "_k2", "_k3", "value"], kind="stable")
    return s.drop(columns=["_sr", "_k1", "_k2", "_k3"]).reset_index(drop=True)


def best_value(df: pd.DataFrame, param: str) -> pd.DataFrame:
    """Per rho, the row of the best value of `param` (see `rank_values`)."""
    ranked = rank_values(value_stats(df, param))
    return ranked.groupby("rho", sort=True).head(1).reset_index(drop=True)


def worst_value(df: pd.DataFrame, param: str) -> pd.DataFrame:
    ranked = rank_values(value_stats(df, param), worst=True)
    return ranked.groupby("rho", sort=True).head(1).reset_index(drop=True)
