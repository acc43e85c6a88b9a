"""Success against world difficulty: the BARN metrics (Perille et al. 2020) that every
episode result records (`navtuner_cli.worlds.difficulty`), next to the paper's
obstacle-count axis.

- `means_table`: the five metrics' means per world and obstacle level.
- `correlations`: per tuner and metric, the episode-level point-biserial
  correlation of success (1 / 0) with the metric, with its two-sided p-value.
- `binned`: SR in quantile bins of a metric with 95 % Wilson intervals.
- `figure`: one panel per axis (obstacles placed, then the five metrics), one
  line per tuner, SR per bin with its interval at the bin's mean value.

Episodes recorded before the metrics existed carry NaN and are left out of every
number here (counted in `n`); each function raises ValueError when no episode
has them, which the report turns into a note.
"""

from __future__ import annotations

import numpy as np
import pandas as pd

from analysis import metrics, style
from analysis.loading import DIFFICULTY_COLUMNS
from navtuner_cli.worlds.difficulty import METRICS

LABELS = {
    "distance_closest_obstacle": "closest obstacle [m]",
    "average_visibility": "average visibility [m]",
    "dispersion": "dispersion [-]",
    "characteristic_dimension": "characteristic dimension [m]",
    "tortuosity": "tortuosity [-]",
}
SHORT = {
    "distance_closest_obstacle": "DCO [m]",
    "average_visibility": "AV [m]",
    "dispersion": "Disp",
    "characteristic_dimension": "CD [m]",
    "tortuosity": "Tort",
}
PLACED = "obstacles_placed"


def with_difficulty(ev: pd.DataFrame) -> pd.DataFrame:
    """Finished episodes whose result records all five metrics."""
    d = metrics.finished(ev)
    cols = [c for c in DIFFICULTY_COLUMNS if c in d]
    if len(cols) < len(DIFFICULTY_COLUMNS):
        raise ValueError("no difficulty metrics in the loaded episodes")
    d = d[d[cols].notna().all(axis=1)]
    if d.empty:
        raise ValueError("no episode records the difficulty metrics (recorded before them?)")
    return d


def means_table(ev: pd.DataFrame) -> pd.DataFrame:
    """Per world and obstacle level: episodes, mean obstacles placed, the five means."""
    d = with_difficulty(ev)
    key = "scene" if "scene" in d else "world"
    # Every tuner drives the same worlds at a level: count each world (seed) once.
    d = d.drop_duplicates([key, "fraction", "seed", "rho", "placement"])
    g = d.groupby([key, "fraction"], dropna=False)
    out = g[list(DIFFICULTY_COLUMNS)].mean()
    out.columns = [SHORT[m] for m in METRICS]
    out.insert(0, "placed", g[PLACED].mean())
    out.insert(0, "worlds", g.size())
    out = out.reset_index().rename(columns={key: "world", "fraction": "level"})
    order = {s: i for i, s in enumerate(metrics.scene_order(out["world"].unique()))}
    out = out.assign(_o=out["world"].map(order)).sort_values(["_o", "level"])
    return out.drop(columns="_o").reset_index(drop=True)


def correlations(ev: pd.DataFrame) -> pd.DataFrame:
    """Per tuner and metric (and obstacles placed): the point-biserial correlation
    of success with the value over all its episodes, the two-sided p-value that
    it is zero, and n. NaN where success or the metric does not vary."""
    from scipy import stats

    d = with_difficulty(ev)
    rows = []
    for tuner in style.tuner_order(d["tuner"].unique()):
        t = d[d["tuner"] == tuner]
        ok = metrics.is_success(t).to_numpy(dtype=float)
        for name, col in [(PLACED, PLACED), *zip(METRICS, DIFFICULTY_COLUMNS, strict=True)]:
            x = t[col].to_numpy(dtype=float)
            r, p = np.nan, np.nan
            if len(t) > 2 and np.ptp(ok) > 0 and np.ptp(x) > 0:
                res = stats.pointbiserialr(ok, x)
                r, p = float(res.statistic), float(res.pvalue)
            rows.append(
                {
                    "tuner": tuner,
                    "metric": "obstacles placed" if name == PLACED else LABELS[name],
                    "n": len(t),
                    "SR (%)": 100 * ok.mean() if len(t) else np.nan,
                    "r_pb": r,
                    "p": p,
                }
            )
    return pd.DataFrame(rows)


def binned(d: pd.DataFrame, col: str, bins: int = 5) -> pd.DataFrame:
    """SR per quantile bin of `col` (at most `bins`, the last one closed; with no more
    distinct values than `bins`, one bin per value), with the bin's range and mean,
    n, successes and 95 % Wilson bounds."""
    x = d[col].to_numpy(dtype=float)
    values = np.unique(x)
    if len(values) <= bins:  # few distinct values (obstacle levels): one bin each
        edges = np.append(values, values[-1])
        idx = np.searchsorted(values, x)
    else:
        edges = np.unique(np.quantile(x, np.linspace(0.0, 1.0, bins + 1)))
        idx = np.clip(np.searchsorted(edges, x, side="right") - 1, 0, len(edges) - 2)
    ok = metrics.is_success(d).to_numpy()
    rows = []
    for b in range(len(edges) - 1):
        m = idx == b
        if not m.any():
            continue
        n, k = int(m.sum()), int(ok[m].sum())
        lo, hi = metrics.wilson_interval(k, n)
        rows.append(
            {"lo": edges[b], "hi": edges[b + 1], "x": float(x[m].mean()), "n": n,
             "successes": k, "sr": k / n, "sr_lo": lo, "sr_hi": hi}
        )  # fmt: skip
    return pd.DataFrame(rows)


def figure(ev: pd.DataFrame, bins: int = 5):
    """SR against obstacles placed and against each metric, binned per tuner."""
    d = with_difficulty(ev)
    axes = [PLACED, *DIFFICULTY_COLUMNS]
    labels = ["obstacles placed", *(LABELS[m] for m in METRICS)]
    tuners = style.tuner_order(d["tuner"].unique())
    cols = 3
    rows = int(np.ceil(len(axes) / cols))
    with style.rc_context():
        fig = style.new_figure(style.PANEL_WIDTH * cols * 0.8, style.PANEL_HEIGHT * rows + 0.5)
        handles = {}
        for i, (col, label) in enumerate(zip(axes, labels, strict=True)):
            ax = fig.add_subplot(rows, cols, i + 1)
            for tuner in tuners:
                st = style.tuner_style(tuner)
                b = binned(d[d["tuner"] == tuner], col, bins)
                # Clipped: at SR 0 or 1 a bound can miss it by a rounding error.
                err = np.clip(
                    100 * np.vstack([b["sr"] - b["sr_lo"], b["sr_hi"] - b["sr"]]), 0, None
                )
                h = ax.errorbar(
                    b["x"], 100 * b["sr"], yerr=err, color=st.color, marker=st.marker,
                    linestyle=st.linestyle, capsize=0, elinewidth=0.6, label=st.label,
                )  # fmt: skip
                handles.setdefault(tuner, h)
            ax.set_xlabel(label)
            ax.set_ylim(-3, 103)
            if i % cols == 0:
                ax.set_ylabel("success rate (%)")
        legend = [style.tuner_label(t) for t in tuners]
        style.figure_legend(fig, [handles[t] for t in tuners], legend)
    return fig
