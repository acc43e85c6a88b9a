"""The study's tables as DataFrames, and their Markdown / HTML rendering.

Table I (sensitivity to the swept parameters per spacing rho), Table II (maze
success rate on the training vs a different wall layout), the per-cell success
rates behind Fig. 5, dSR per world and tuner, the per-tuner summary (mean SR
and mean dSR across worlds, the paper's headline numbers), episode counts and
error episodes. Rates in the returned frames are percentages where the column
name says "(%)", fractions 0..1 otherwise.
"""

from __future__ import annotations

import html
import math
import re

import numpy as np
import pandas as pd

from analysis import metrics, style
from navtuner_cli import params as P

# --- Table I ----------------------------------------------------------------------------------


def sensitivity(df: pd.DataFrame, params=None) -> pd.DataFrame:
    """Table I, long form: per swept parameter and rho, best vs worst value.

    dSR = SR(best) - SR(worst) in percentage points. dPL = mean PL over
    successes of the worst value minus that of the best value (the paper's
    "the path length increases by 7.68 m"); PL span = max - min of the mean
    PL over all values at that rho, which never depends on the ranking.
    p (equal SR) is the chi-square test of homogeneity of the success counts over
    all values at that rho: best minus worst of several noisy rates is large even
    when the parameter does nothing (with 50 runs per value and 10 values, about
    20 points at SR 0.6), so p says whether the values differ beyond chance.
    """
    params = metrics.swept_parameters(df) if params is None else list(params)
    rows = []
    for name in params:
        stats = metrics.value_stats(df, name)
        if stats.empty:
            continue
        best = metrics.rank_values(stats).groupby("rho").head(1).set_index("rho")
        worst = metrics.rank_values(stats, worst=True).groupby("rho").head(1).set_index("rho")
        span = stats.groupby("rho")["path_length"].agg(lambda s: s.max() - s.min())
        n = stats.groupby("rho")["n"].sum()
        p_equal = stats.groupby("rho").apply(
            lambda s: homogeneity_p(s["successes"], s["n"]), include_groups=False
        )
        for rho in sorted(best.index):
            b, w = best.loc[rho], worst.loc[rho]
            rows.append(
                {
                    "parameter": name,
                    "rho": float(rho),
                    "best": b["value"],
                    "worst": w["value"],
                    "sr_best": b["sr"],
                    "sr_worst": w["sr"],
                    "dSR (%)": 100.0 * (b["sr"] - w["sr"]),
                    "pl_best": b["path_length"],
                    "pl_worst": w["path_length"],
                    "dPL (m)": w["path_length"] - b["path_length"],
                    "PL span (m)": span.loc[rho],
                    "p (equal SR)": float(p_equal.loc[rho]),
                    "values": int((stats["rho"] == rho).sum()),
                    "n": int(n.loc[rho]),
                }
            )
    return pd.DataFrame(rows)


def homogeneity_p(successes, n) -> float:
    """p-value of the chi-square test that every group has the same success rate
    (successes[i] of n[i] runs); 1.0 when there is nothing to tell apart (one
    group, or every run a success, or every run a failure)."""
    from scipy.stats import chi2_contingency

    k = np.asarray(successes, dtype=float)
    m = np.asarray(n, dtype=float)
    if len(m) < 2 or k.sum() == 0 or k.sum() == m.sum():
        return 1.0
    return float(chi2_contingency(np.stack([k, m - k], axis=1), correction=False)[1])


def sensitivity_wide(long: pd.DataFrame) -> pd.DataFrame:
    """Table I as in the paper: one row per spacing, dSR and dPL per parameter."""
    if long.empty:
        return pd.DataFrame()
    cols = {}
    for name in [p for p in P.NAMES if p in set(long["parameter"])]:
        part = long[long["parameter"] == name].set_index("rho")
        sym = P.SYMBOLS[name]
        cols[f"{sym} dSR (%)"] = part["dSR (%)"]
        cols[f"{sym} dPL (m)"] = part["dPL (m)"]
        cols[f"{sym} p"] = part["p (equal SR)"]
    wide = pd.DataFrame(cols)
    wide.index.name = "spacing rho (m)"
    return wide.sort_index().reset_index()


# --- Table II ---------------------------------------------------------------------------------


def wall_groups(ev: pd.DataFrame, world: str = "maze", fraction: float | None = None):
    """The episodes of `world` at one obstacle level with a `walls` column ("same":
    layout 0, "different": every other layout), and that level: `fraction`, or the
    highest level run on both groups; None without both groups."""
    d = ev[ev["world"] == world] if len(ev) else ev
    if d.empty:
        return None
    d = d.assign(walls=np.where(d["layout"] == 0, "same", "different"))
    if d["walls"].nunique() < 2:
        return None
    if fraction is None:
        both = d.groupby("fraction")["walls"].nunique()
        both = both[both == 2]
        if both.empty:
            return None
        fraction = float(both.index.max())
    return d[np.isclose(d["fraction"], fraction)], fraction


def layout_success(ev: pd.DataFrame, world: str = "maze", fraction: float | None = None):
    """Table II: SR (%) per tuner on layout 0 ("same") vs other layouts ("different").

    `ev` is `metrics.evaluation_rows(df)`. The obstacle level is `fraction`, or
    the highest level run on both layouts (the paper: 200 obstacles, the
    maximum). Returns (wide table indexed same/different with one column per
    tuner, long table with n and successes), or None when the data has no
    runs of `world` on both layout groups.
    """
    got = wall_groups(ev, world, fraction)
    if got is None:
        return None
    d, fraction = got
    long = metrics.cell_stats(d, ["walls", "tuner"])
    long["sr (%)"] = 100.0 * long["sr"]
    long["fraction"] = fraction
    long = ordered(long)
    order = style.tuner_order(long["tuner"])
    wide = long.pivot(index="walls", columns="tuner", values="sr (%)")
    wide = wide.reindex(index=["same", "different"], columns=order)
    wide.columns.name = None
    wide.index.name = "walls"
    wide.attrs["fraction"] = fraction
    wide.attrs["placed"] = float(d["obstacles_placed"].mean())
    return wide, long


# --- evaluation tables ------------------------------------------------------------------------


def success_table(ev: pd.DataFrame) -> pd.DataFrame:
    """Per (scene, obstacle level, tuner): n, SR with Wilson bounds, PL/time over successes.

    `placed` is the level's mean obstacles placed over all tuners (the x of Figs. 5-7).
    """
    stats = metrics.cell_stats(ev, ["scene", "fraction", "tuner"])
    levels = metrics.obstacle_levels(ev)[["scene", "fraction", "placed"]]
    stats = stats.drop(columns="obstacles_placed", errors="ignore").merge(
        levels, on=["scene", "fraction"], how="left"
    )
    return ordered(stats)


def delta_table(stats: pd.DataFrame) -> pd.DataFrame:
    """dSR per scene and tuner from `success_table`; SRs in percent."""
    d = metrics.delta_sr(stats, by=("scene", "tuner"), over="fraction")
    for c in ("sr_max", "sr_min", "sr_mean", "dsr"):
        d[c] = 100.0 * d[c]
    return ordered(d).rename(
        columns={
            "sr_max": "SR max (%)",
            "sr_min": "SR min (%)",
            "sr_mean": "SR mean (%)",
            "dsr": "dSR (%)",
        }
    )


def summary(delta: pd.DataFrame) -> pd.DataFrame:
    """Per tuner: mean over scenes of the mean SR across levels, and of dSR (both %)."""
    g = delta.groupby("tuner")
    out = pd.DataFrame(
        {
            "scenes": g["scene"].nunique(),
            "mean SR (%)": g["SR mean (%)"].mean(),
            "mean dSR (%)": g["dSR (%)"].mean(),
        }
    )
    out = out.reindex(style.tuner_order(out.index))
    out.index.name = "tuner"
    return out.reset_index()


def variant(df: pd.DataFrame) -> pd.Series:
    """The parameters a row sets off their defaults, as 'd_LA=1.5, f_GP=0.25' ('' for DV)."""
    parts = pd.Series("", index=df.index, dtype=object)
    for name in P.NAMES:
        col = f"param.{name}"
        if col not in df:
            continue
        v = df[col].astype(float)
        off = ~np.isclose(v, float(getattr(P.DEFAULTS, name))) & v.notna()
        text = P.SYMBOLS[name] + "=" + v.map(lambda x: f"{x:g}")
        parts = parts.where(~off, parts + np.where(parts == "", "", ", ") + text)
    return parts


def episode_counts(df: pd.DataFrame) -> pd.DataFrame:
    """Episodes per cell (run, world, layout, level, rho, parameter variant, tuner):
    finished and error episodes."""
    keys = ["run", "world", "layout", "fraction", "rho", "variant", "tuner"]
    d = df.assign(
        done=(df["status"] == "done").astype(int),
        errors=(df["status"] == "error").astype(int),
        variant=variant(df).replace("", "DV"),
    )
    out = d.groupby(keys, dropna=False)[["done", "errors"]].sum().reset_index()
    return ordered(out)


def error_table(df: pd.DataFrame) -> pd.DataFrame:
    """Error episodes with the last line of their traceback."""
    e = df[df["status"] == "error"]
    cols = ["run", "key", "world", "layout", "fraction", "tuner", "seed"]

    def last_line(text) -> str:
        if not isinstance(text, str) or not text.strip():
            return ""
        return text.strip().splitlines()[-1][:200]

    out = e[cols].copy()
    out["error"] = e["error"].map(last_line)
    return out.reset_index(drop=True)


def _rank_by(order):
    return lambda c: c.astype(object).map({v: i for i, v in enumerate(order(c.unique()))})


# Sort keys in priority order; categorical ones rank by the paper's order.
_RANKS = {
    "walls": _rank_by(lambda _: ["same", "different"]),
    "scene": _rank_by(metrics.scene_order),
    "world": _rank_by(style.world_order),
    "run": None,
    "parameter": _rank_by(lambda _: P.NAMES),
    "rho": None,
    "layout": None,
    "fraction": None,
    "variant": None,
    "tuner": _rank_by(style.tuner_order),
}


def ordered(df: pd.DataFrame) -> pd.DataFrame:
    """Rows in the paper's order: walls same/different, scenes by world, level, tuner family."""
    keys = [k for k in _RANKS if k in df]
    if df.empty or not keys:
        return df
    rank = pd.DataFrame({k: df[k] if _RANKS[k] is None else _RANKS[k](df[k]) for k in keys})
    order = rank.sort_values(keys, kind="stable", na_position="last").index
    return df.loc[order].reset_index(drop=True)


# --- rendering --------------------------------------------------------------------------------


def _fmt(value, digits: int) -> str:
    if value is None:
        return ""
    if isinstance(value, float | np.floating):
        if math.isnan(value):
            return "-"
        if float(value).is_integer() and abs(value) < 1e6 and digits == 0:
            return f"{int(value)}"
        return f"{value:.{digits}f}"
    return str(value)


_P_COLUMN = re.compile(r"^p($|[ _])")  # p, p_mcnemar, "p McNemar", "p dSR (bootstrap)"


def p_text(p) -> str:
    """A p-value as every table shows it: "< 0.001" below 0.001, else three decimals."""
    if p is None or (isinstance(p, float | np.floating) and math.isnan(p)):
        return "-"
    p = float(p)
    return "< 0.001" if p < 0.001 else f"{p:.3f}"


def _cells(df: pd.DataFrame, digits) -> tuple[list[str], list[list[str]]]:
    header = [str(c) for c in df.columns]
    is_p = [bool(_P_COLUMN.match(str(c))) for c in df.columns]
    rows = []
    for rec in df.itertuples(index=False):
        row = []
        for col, v, p in zip(df.columns, rec, is_p, strict=True):
            if p and isinstance(v, int | float | np.integer | np.floating):
                row.append(p_text(v))
                continue
            d = digits.get(col, 2) if isinstance(digits, dict) else digits
            row.append(_fmt(v, d))
        rows.append(row)
    return header, rows


def to_markdown(df: pd.DataFrame, digits=2) -> str:
    """A GitHub-style pipe table; `digits` is one int or {column: int}."""
    header, rows = _cells(df, digits)

    def esc(s: str) -> str:
        return s.replace("|", "\\|").replace("\n", " ")

    lines = ["| " + " | ".join(map(esc, header)) + " |", "|" + "---|" * len(header)]
    lines += ["| " + " | ".join(map(esc, r)) + " |" for r in rows]
    return "\n".join(lines) + "\n"


def to_html(df: pd.DataFrame, digits=2) -> str:
    header, rows = _cells(df, digits)
    head = "".join(f"<th>{html.escape(h)}</th>" for h in header)
    body = "".join(
        "<tr>" + "".join(f"<td>{html.escape(c)}</td>" for c in r) + "</tr>" for r in rows
    )
    return f"<table><thead><tr>{head}</tr></thead><tbody>{body}</tbody></table>"


def display(df: pd.DataFrame) -> pd.DataFrame:
    """Readable names for presentation: tuner labels, scene labels."""
    out = df.copy()
    if "tuner" in out:
        out["tuner"] = out["tuner"].map(style.tuner_label)
    if "scene" in out:
        out["scene"] = out["scene"].map(metrics.scene_label)
    return out
