"""The study's figures: DataFrames in, matplotlib Figures out (no files, no pyplot state).

Fig. 4 best value vs rho; Fig. 5 SR vs obstacles placed with 95 % Wilson
intervals, and dSR dots; Figs. 6 / 7 path length / traversal time over each
method's successes and over the runs all methods completed (Figs. 5-7: one row per
scene, one column per tuner family, DV in every panel); Fig. 8 SR and dSR
of egoTEB vs the NavTuner variants; DQN training curves.

Functions taking episodes expect `metrics.evaluation_rows(df)` (a `scene`
column); each raises ValueError when the data cannot make the figure, which
the report turns into a note. Matplotlib is imported inside the functions, so
importing `analysis` stays light.
"""

from __future__ import annotations

import textwrap

import numpy as np
import pandas as pd

from analysis import metrics, style, tables, value_selection
from navtuner_cli import params as P

NAVTUNER_SYSTEMS = ("fixed", "dqn_2d_scratch", "dqn_2d_warm", "dqn_2d_long", "dqn_7d")


def _scenes(ev: pd.DataFrame) -> list[str]:
    if ev.empty or "scene" not in ev:
        raise ValueError("no evaluation episodes")
    return metrics.scene_order(ev["scene"].unique())


def _xticks(ax, levels: pd.DataFrame) -> None:
    xs = levels["placed"].to_numpy(dtype=float)
    xs = xs[np.isfinite(xs)]
    if xs.size:
        ax.set_xticks(np.unique(np.round(xs, 1)))
        ax.xaxis.set_major_formatter("{x:.0f}")


# --- Fig. 4 -----------------------------------------------------------------------------------


def best_values(table: dict):
    """Fig. 4: best value of each parameter vs spacing rho, one panel per parameter."""
    value_selection.validate(table)
    names = [n for n in P.NAMES if n in table["parameters"]]
    rows, cols = style.grid_shape(len(names))
    with style.rc_context():
        fig = style.new_figure(style.PANEL_WIDTH * cols, 0.75 * style.PANEL_HEIGHT * rows + 0.2)
        axes = fig.subplots(rows, cols, squeeze=False, sharex=True)
        rhos = np.asarray(table["rhos"], dtype=float)
        for i, name in enumerate(names):
            ax = axes.flat[i]
            best = np.asarray(table["parameters"][name]["best"], dtype=float)
            ax.plot(rhos, best, marker="o", color=style.tuner_color("oracle"), linestyle="-")
            bins = np.asarray(P.BINS[name], dtype=float)
            if bins.min() > 0 and bins.max() / bins.min() >= 8:  # geometric bins: log axis
                ax.set_yscale("log", base=2)
                fmt = _frac if name == "planner_frequency" else "{:g}".format
                ax.set_yticks(bins, [fmt(b) for b in bins])
                ax.minorticks_off()
            else:
                lo, hi = bins.min(), bins.max()
                ax.set_ylim(lo - 0.05 * (hi - lo), hi + 0.05 * (hi - lo))
                ticks = bins if len(bins) <= 6 else bins[::2]
                ax.set_yticks(ticks)
            ax.set_ylabel(style.param_label(name))
            ax.set_xticks(rhos)
            ax.set_title(f"best {P.SYMBOLS[name]}")
        for ax in axes.flat[len(names) :]:
            ax.set_visible(False)
        for ax in axes[-1]:
            ax.set_xlabel("obstacle spacing rho (m)")
        for i in range(len(names), rows * cols):
            r = i // cols
            if r > 0:
                axes[r - 1, i % cols].set_xlabel("obstacle spacing rho (m)")
                axes[r - 1, i % cols].xaxis.set_tick_params(labelbottom=True)
    return fig


def _frac(v: float) -> str:
    """Bin tick label: 1/16 for unit fractions (f_GP bins), else the value."""
    inv = 1.0 / v
    if v < 1 and abs(inv - round(inv)) < 1e-9:
        return f"1/{round(inv):d}"
    return f"{v:g}"


# --- small multiples: one row per scene, one column per tuner family -------------------------

DV = metrics.FIXED_PRESET  # the tuner drawn in every family panel, as the grey reference
SMALL_WIDTH = 1.75  # [in] one family column: four fill the double-column text width
SMALL_HEIGHT = 1.45  # [in] one scene row


def family_columns(ev: pd.DataFrame) -> dict[str, list[str]]:
    """{family: its tuners other than DV}, one entry per column of Figs. 5-7: the
    families of `style.tuner_families` (by name, and by tuner kind where `ev` has it)
    with a tuner other than DV in the data."""
    kinds = {}
    if "tuner_kind" in ev:
        kinds = ev.drop_duplicates("tuner").set_index("tuner")["tuner_kind"].to_dict()
    families = style.tuner_families(ev["tuner"].unique(), kinds)
    out = {f: [t for t in ts if t != DV] for f, ts in families.items()}
    return {f: ts for f, ts in out.items() if ts}


def _grid_width(columns: int) -> float:
    """Family columns fill the text width (two paper columns), wider beyond four."""
    return max(SMALL_WIDTH * columns, style.PANEL_WIDTH * min(columns, style.MAX_PANEL_COLUMNS))


def _column_legends(axes_top, families: dict, handles: dict, has_dv: bool) -> None:
    """One legend above each family column, titled with the family, DV first."""
    for ax, (family, tuners) in zip(axes_top, families.items(), strict=True):
        names = ([DV] if has_dv else []) + [t for t in tuners if t in handles]
        if not names:
            continue
        ax.legend([handles[t] for t in names], [style.tuner_label(t) for t in names],
                  title=family, loc="lower center", bbox_to_anchor=(0.5, 1.02), ncol=1,
                  handlelength=1.8, borderaxespad=0.0, title_fontsize=style.FONT)  # fmt: skip


def _reference_line(ax, x, y, band=None):
    """DV in a family panel: a grey line (with its interval as a grey band)."""
    if band is not None:
        ax.fill_between(x, band[0], band[1], color=style.REFERENCE_COLOR, alpha=0.18, lw=0)
    (h,) = ax.plot(x, y, color=style.REFERENCE_COLOR, lw=1.6, marker="s", ms=2.5, zorder=1,
                   label=style.tuner_label(DV))  # fmt: skip
    return h


def _single_level_xlim(ax, xs) -> None:
    xs = np.asarray(xs, float)
    xs = xs[np.isfinite(xs)]
    if xs.size and xs.min() == xs.max():
        half = 0.5 * max(abs(xs[0]), 20.0)
        ax.set_xlim(xs[0] - half, xs[0] + half)


# --- Fig. 5 -----------------------------------------------------------------------------------


def success_rate(ev: pd.DataFrame):
    """Fig. 5: SR vs obstacles placed with 95 % Wilson intervals, one row per scene and
    one column per tuner family (`family_columns`), DV the grey line and band in every
    panel; bottom row, dSR per scene as dots, one colour per tuner, DV the grey dash."""
    scenes = _scenes(ev)
    stats = tables.success_table(ev)
    delta = tables.delta_table(stats)
    families = family_columns(ev)
    has_dv = DV in set(stats["tuner"])
    if not families:
        families = {style.FAMILIES[0]: []} if has_dv else {}
    if not families:
        raise ValueError("no tuner to draw")
    cols = len(families)
    with style.rc_context():
        fig = style.new_figure(_grid_width(cols), SMALL_HEIGHT * (len(scenes) + 1) + 1.2)
        gs = fig.add_gridspec(len(scenes) + 1, cols, height_ratios=[1.0] * len(scenes) + [0.9])
        handles: dict[str, object] = {}
        top = []
        for i, scene in enumerate(scenes):
            s = stats[stats["scene"] == scene]
            for j, tuners in enumerate(families.values()):
                ax = fig.add_subplot(gs[i, j])
                if i == 0:
                    top.append(ax)
                _sr_panel(ax, s, tuners, handles)
                ax.set_ylim(-3, 103)
                _xticks(ax, s.drop_duplicates("fraction"))
                _single_level_xlim(ax, s["placed"])
                if j == 0:
                    ax.set_ylabel(f"{metrics.scene_label(scene)}\nSR (%)")
                else:
                    ax.tick_params(labelleft=False)
                if i == len(scenes) - 1:
                    ax.set_xlabel("obstacles placed")
        dsr = delta["dSR (%)"].to_numpy(float)
        dsr_top = min(103.0, 1.15 * np.nanmax(dsr) + 3.0) if np.isfinite(dsr).any() else 103.0
        for j, tuners in enumerate(families.values()):
            ax = fig.add_subplot(gs[len(scenes), j])
            _delta_dots(ax, delta, scenes, tuners, has_dv)
            ax.set_ylim(-3, dsr_top)
            if j == 0:
                ax.set_ylabel("dSR (%)")
            else:
                ax.tick_params(labelleft=False)
        _column_legends(top, families, handles, has_dv)
    return fig


def _sr_panel(ax, s: pd.DataFrame, tuners: list[str], handles: dict) -> None:
    """One scene x family panel of Fig. 5: DV's reference, then the family's lines."""
    xs = s["placed"].to_numpy(float)
    lo, hi = (np.nanmin(xs), np.nanmax(xs)) if np.isfinite(xs).any() else (0.0, 0.0)
    span = hi - lo if hi > lo else max(abs(hi), 20.0)
    dv = s[s["tuner"] == DV].sort_values("placed")
    if len(dv):
        h = _reference_line(ax, dv["placed"], 100 * dv["sr"], (100 * dv["sr_lo"], 100 * dv["sr_hi"]))
        handles.setdefault(DV, h)
    present = [t for t in tuners if t in set(s["tuner"])]
    step = 0.025 * span  # dodge so the intervals of different tuners stay apart
    for j, t in enumerate(present):
        st = style.tuner_style(t)
        c = s[s["tuner"] == t].sort_values("placed")
        x = c["placed"].to_numpy(float) + (j - (len(present) - 1) / 2) * step
        y = 100 * c["sr"].to_numpy(float)
        err = 100 * np.vstack([c["sr"] - c["sr_lo"], c["sr_hi"] - c["sr"]])
        h = ax.errorbar(
            x, y, yerr=err, color=st.color, marker=st.marker, linestyle=st.linestyle,
            capsize=0, elinewidth=0.6, label=st.label,
        )  # fmt: skip
        handles.setdefault(t, h)


def _delta_dots(ax, delta: pd.DataFrame, scenes: list[str], tuners: list[str], has_dv: bool):
    """dSR of one family per scene: a dot per tuner (dodged), DV a grey dash across."""
    present = [t for t in tuners if t in set(delta["tuner"])]
    width = 0.7 / max(1, len(present))
    if has_dv:
        d = delta[delta["tuner"] == DV].set_index("scene")
        at = [(i, d.loc[s, "dSR (%)"]) for i, s in enumerate(scenes)
              if s in d.index and np.isfinite(d.loc[s, "dSR (%)"])]  # fmt: skip
        if at:
            xs, ys = np.array(at, float).T
            ax.hlines(ys, xs - 0.42, xs + 0.42, color=style.REFERENCE_COLOR, lw=2.0, zorder=1)
    for j, t in enumerate(present):
        st = style.tuner_style(t)
        d = delta[delta["tuner"] == t].set_index("scene")
        xs, ys = [], []
        for i, scene in enumerate(scenes):
            if scene in d.index and np.isfinite(d.loc[scene, "dSR (%)"]):
                xs.append(i + (j - (len(present) - 1) / 2) * width)
                ys.append(d.loc[scene, "dSR (%)"])
        if xs:
            ax.plot(xs, ys, linestyle="none", marker=st.marker, color=st.color, ms=3.5,
                    label=st.label)  # fmt: skip
    for i, scene in enumerate(scenes):
        if not np.isfinite(delta.loc[delta["scene"] == scene, "dSR (%)"]).any():
            ax.text(i, 0.5, "one level:\nno dSR", ha="center", va="center", color="0.4",
                    fontsize=style.FONT_MIN, transform=ax.get_xaxis_transform())  # fmt: skip
    ax.set_xticks(range(len(scenes)), [metrics.scene_short(s) for s in scenes])
    ax.set_xlim(-0.5, len(scenes) - 0.5)
    ax.grid(axis="x", visible=False)
    ax.set_title("dSR: best - worst level", fontsize=style.FONT_MIN)


# --- Figs. 6 and 7 ----------------------------------------------------------------------------

_METRIC_LABEL = {"path_length": "path length (m)", "time": "traversal time (s)"}


def path_metric(ev: pd.DataFrame, metric: str = "path_length"):
    """Figs. 6 / 7: `metric` vs obstacles placed, one row per scene and one column per
    tuner family (`family_columns`), DV the grey line in every panel; top block over
    each method's successes, bottom block over the runs every method of the scene
    completed."""
    if metric not in _METRIC_LABEL:
        raise ValueError(f"metric must be one of {sorted(_METRIC_LABEL)}")
    scenes = _scenes(ev)
    stats = tables.success_table(ev)
    levels = stats.drop_duplicates(["scene", "fraction"])[["scene", "fraction", "placed"]]
    common = metrics.common_success(ev, method="tuner", within=("scene",))
    if common.empty:
        common_stats = stats.iloc[0:0]
    else:
        common_stats = (
            common.groupby(["scene", "fraction", "tuner"])[metric]
            .agg(["mean", "size"])
            .reset_index()
            .rename(columns={"mean": metric, "size": "n"})
            .merge(levels, on=["scene", "fraction"], how="left")
        )
    if stats[metric].notna().sum() == 0:
        raise ValueError("no successful episodes")
    families = family_columns(ev) or {style.FAMILIES[0]: []}
    has_dv = DV in set(stats["tuner"])
    cols = len(families)
    with style.rc_context():
        fig = style.new_figure(_grid_width(cols), 2 * SMALL_HEIGHT * len(scenes) + 1.6)
        parts = fig.subfigures(2, 1, height_ratios=[len(scenes) + 0.9, len(scenes) + 0.2])
        handles: dict[str, object] = {}
        top = []
        sections = (
            (stats, "Over the successful runs of each method"),
            (common_stats, "Over the runs that all methods completed (same world, level, seed)"),
        )
        for k, (sub, (data, heading)) in enumerate(zip(parts, sections, strict=True)):
            sub.suptitle(heading, fontweight="bold")
            axes = sub.subplots(len(scenes), cols, squeeze=False, sharey="row")
            for i, scene in enumerate(scenes):
                s = data[data["scene"] == scene] if len(data) else data
                lv = levels[levels["scene"] == scene]
                for j, tuners in enumerate(families.values()):
                    ax = axes[i, j]
                    if k == 0 and i == 0:
                        top.append(ax)
                    _metric_panel(ax, s, tuners, metric, handles)
                    _xticks(ax, lv)
                    _single_level_xlim(ax, lv["placed"])
                    if j == 0:
                        ax.set_ylabel(f"{metrics.scene_label(scene)}\n{_METRIC_LABEL[metric]}")
                    if i == len(scenes) - 1:
                        ax.set_xlabel("obstacles placed")
        _column_legends(top, families, handles, has_dv)
    return fig


def _metric_panel(ax, s: pd.DataFrame, tuners: list[str], metric: str, handles: dict) -> None:
    """One scene x family panel of Figs. 6 / 7: DV's reference, then the family's lines."""
    if s.empty or s[metric].notna().sum() == 0:
        ax.text(0.5, 0.5, "no run completed\nby all", transform=ax.transAxes,
                ha="center", va="center", color="0.4")  # fmt: skip
        return
    dv = s[s["tuner"] == DV].sort_values("placed")
    if dv[metric].notna().any():
        handles.setdefault(DV, _reference_line(ax, dv["placed"], dv[metric]))
    for t in tuners:
        c = s[s["tuner"] == t].sort_values("placed")
        if c.empty or c[metric].notna().sum() == 0:
            continue
        st = style.tuner_style(t)
        (h,) = ax.plot(
            c["placed"], c[metric], color=st.color, marker=st.marker,
            linestyle=st.linestyle, label=st.label,
        )  # fmt: skip
        handles.setdefault(t, h)


def common_table(ev: pd.DataFrame) -> pd.DataFrame:
    """Means over the runs all methods of a scene completed (the bottom rows of Figs. 6/7)."""
    common = metrics.common_success(ev, method="tuner", within=("scene",))
    if common.empty:
        return pd.DataFrame(columns=["scene", "fraction", "tuner", "n", "path_length", "time"])
    g = common.groupby(["scene", "fraction", "tuner"])
    out = g[["path_length", "time"]].mean()
    out.insert(0, "n", g.size())
    return tables.ordered(out.reset_index())


# --- Fig. 8 -----------------------------------------------------------------------------------


def navtuner_systems(ev: pd.DataFrame) -> list[str]:
    present = set(ev["tuner"].unique()) if len(ev) else set()
    return [t for t in NAVTUNER_SYSTEMS if t in present]


def navtuner_table(ev: pd.DataFrame) -> pd.DataFrame:
    """Per system and scene: mean SR over obstacle levels and dSR, in percent (Fig. 8)."""
    systems = navtuner_systems(ev)
    d = ev[ev["tuner"].isin(systems)]
    if d.empty:
        return pd.DataFrame(columns=["tuner", "scene", "SR mean (%)", "dSR (%)"])
    delta = tables.delta_table(tables.success_table(d))
    return delta[["tuner", "scene", "levels", "SR mean (%)", "dSR (%)"]]


def navtuner(ev: pd.DataFrame):
    """Fig. 8: SR (tall pale bars) and dSR (overlaid dark bars) per scene, grouped by
    system: fixed egoTEB, 2D and 7D NavTuner; the numbers are printed on the bars."""
    systems = navtuner_systems(ev)
    if len(systems) < 2:
        raise ValueError("needs the fixed tuner and a NavTuner (dqn_2d_*, dqn_7d) in the data")
    table = navtuner_table(ev)
    scenes = metrics.scene_order(table["scene"].unique())
    n_bars = len(systems) * len(scenes)
    cols = 1 if n_bars <= 12 else 2
    letters = [metrics.scene_short(s) for s in scenes]
    with style.rc_context():
        fig = style.new_figure(style.PANEL_WIDTH * cols, style.PANEL_HEIGHT + 0.3)
        ax = fig.add_subplot()
        gap = 1.0
        ticks, ticklabels, centers = [], [], []
        x0 = 0.0
        for t in systems:
            st = style.tuner_style(t)
            part = table[table["tuner"] == t].set_index("scene")
            xs = []
            for k, scene in enumerate(scenes):
                x = x0 + k
                xs.append(x)
                ticks.append(x)
                ticklabels.append(letters[k])
                if scene not in part.index:
                    continue
                sr = float(part.loc[scene, "SR mean (%)"])
                dsr = float(part.loc[scene, "dSR (%)"])
                ax.bar(x, sr, width=0.85, color=st.color, alpha=0.3, edgecolor=st.color,
                       linewidth=0.6)  # fmt: skip
                top = max(sr, dsr) if np.isfinite(dsr) else sr
                ax.text(x, top + 1.0, f"{sr:.0f}", ha="center", va="bottom",
                        fontsize=style.FONT_MIN)  # fmt: skip
                if np.isfinite(dsr):
                    ax.bar(x, dsr, width=0.5, color=st.color)
                    if dsr > sr - 9 and dsr >= 12:  # the SR label sits there: write inside
                        ax.text(x, dsr - 1.0, f"{dsr:.0f}", ha="center", va="top",
                                fontsize=style.FONT_MIN, color="white")  # fmt: skip
                    else:
                        ax.text(x, dsr + 1.0, f"{dsr:.0f}", ha="center", va="bottom",
                                fontsize=style.FONT_MIN, color=st.color)  # fmt: skip
            centers.append((float(np.mean(xs)), style.SYSTEM_LABELS.get(t, st.label)))
            x0 += len(scenes) + gap
        ax.set_xticks(ticks, ticklabels)
        ax.tick_params(axis="x", length=0)
        for c, label in centers:
            ax.annotate(label, (c, 0), xycoords=("data", "axes fraction"), xytext=(0, -16),
                        textcoords="offset points", ha="center", va="top")  # fmt: skip
        ax.set_ylim(0, 112)
        ax.set_yticks([0, 20, 40, 60, 80, 100])
        ax.set_ylabel("SR / dSR (%)")
        ax.grid(axis="x", visible=False)
        ax.set_xlim(-0.7, x0 - gap - 0.3)
    return fig


# --- DQN training -----------------------------------------------------------------------------


def training(logs: dict[str, pd.DataFrame], window: int | None = None):
    """DQN training curves vs rollout: return (raw and running mean), SR over the
    logged window, epsilon and loss; one colour per log."""
    if not logs:
        raise ValueError("no training logs")
    with style.rc_context():
        fig = style.new_figure(style.PANEL_WIDTH * 2, style.PANEL_HEIGHT * 2 + 0.3)
        axes = fig.subplots(2, 2, sharex=True, squeeze=False)
        ax_ret, ax_sr, ax_eps, ax_loss = axes.flat
        handles, labels = [], []
        positive_loss = True
        for name, log in logs.items():
            color = style.tuner_color(_tuner_of(name))
            x = log["rollout"].to_numpy(float)
            ret = log["return"].astype(float)
            w = window or max(1, min(50, len(log) // 10))
            ax_ret.plot(x, ret, color=color, alpha=0.25, linewidth=0.5)
            (h,) = ax_ret.plot(x, ret.rolling(w, min_periods=1).mean(), color=color)
            handles.append(h)
            labels.append(name)
            ax_sr.plot(x, 100 * log["sr_window"].astype(float), color=color)
            ax_eps.plot(x, log["epsilon"].astype(float), color=color)
            loss = log["loss"].astype(float)
            ax_loss.plot(x, loss, color=color)
            finite = loss[np.isfinite(loss)]
            # log scale only when the loss spans decades; small ranges read better linear
            positive_loss &= bool(
                len(finite) and (finite > 0).all() and finite.max() > 30 * finite.min()
            )
        ax_ret.set_ylabel("episode return")
        ax_ret.set_title("return (thin: per rollout, thick: running mean)")
        ax_sr.set_ylabel("success rate (%)")
        ax_sr.set_title("success rate over the logged window")
        ax_sr.set_ylim(-3, 103)
        ax_eps.set_ylabel("epsilon")
        ax_eps.set_title("exploration rate")
        ax_loss.set_ylabel("TD loss")
        ax_loss.set_title("loss")
        if positive_loss:
            ax_loss.set_yscale("log")
        for ax in axes[-1]:
            ax.set_xlabel("rollout")
        style.figure_legend(fig, handles, labels, ncol=min(len(labels), 3))
    return fig


def greedy_curves(curves: dict):
    """One panel per training: greedy SR per snapshot with its DV and best-fixed levels."""
    from analysis.training_curves import draw_greedy_curve

    if not curves:
        raise ValueError("no greedy evaluation logs")
    n = len(curves)
    cols = min(n, 2)
    rows = (n + cols - 1) // cols
    with style.rc_context():
        fig = style.new_figure(style.PANEL_WIDTH * cols, style.PANEL_HEIGHT * rows + 0.3)
        axes = fig.subplots(rows, cols, squeeze=False, sharey=True)
        for ax, (name, (log, ref)) in zip(axes.flat, curves.items(), strict=False):
            draw_greedy_curve(
                ax, log.to_dict("records"), ref.to_dict("records"), label="greedy",
                color=style.tuner_color(_tuner_of(name)),
            )  # fmt: skip
            ax.set_title(name, fontsize=8)
        for ax in list(axes.flat)[n:]:
            ax.set_visible(False)
    return fig


FOREST_MAX_ROWS = 60  # beyond this the forest shows only the pooled rows (level 'all')


def paired_forest(t: pd.DataFrame, reference: str = "DV"):
    """SR(tuner) - SR(reference) with 95 % intervals, one row per (scene, level, tuner);
    only the per-scene pooled rows when there are more than FOREST_MAX_ROWS. A
    `reference` column (`paired.paired_vs_best_fixed`) names each row's reference."""
    if t.empty:
        raise ValueError("no paired comparisons")
    if len(t) > FOREST_MAX_ROWS and (t["level"] == "all").any():
        t = t[t["level"] == "all"]
    with style.rc_context():
        fig = style.new_figure(style.PANEL_WIDTH * 1.6, 0.6 + 0.22 * len(t))
        ax = fig.subplots()
        y = np.arange(len(t))[::-1]
        for yi, (_, r) in zip(y, t.iterrows(), strict=True):
            color = style.tuner_color(r["tuner"])
            ax.plot([100 * r["diff_lo"], 100 * r["diff_hi"]], [yi, yi], color=color, lw=1.5)
            ax.plot(100 * r["diff"], yi, "o", color=color, ms=4)
            p = tables.p_text(r["p_mcnemar"])
            ax.annotate(f"p {p}" if p.startswith("<") else f"p = {p}", (1.0, yi),
                        xycoords=("axes fraction", "data"), xytext=(3, 0),
                        textcoords="offset points", va="center", fontsize=6)  # fmt: skip
        ax.axvline(0, color="0.4", lw=0.8)

        def label(r) -> str:
            vs = f" vs {style.tuner_style(r['reference']).short}" if "reference" in r else ""
            return (f"{metrics.scene_label(r['scene'])} | {r['level']} | "
                    f"{style.tuner_style(r['tuner']).short}{vs} (n={r['n_pairs']})")  # fmt: skip

        ax.set_yticks(y, [label(r) for _, r in t.iterrows()], fontsize=6)
        names = list(dict.fromkeys([*t["tuner"], *(t["reference"] if "reference" in t else [])]))
        key = "; ".join(f"{style.tuner_style(n).short} = {style.tuner_label(n)}" for n in names
                        if style.tuner_style(n).short != style.tuner_label(n))  # fmt: skip
        note = textwrap.fill(f"p: exact McNemar test on the discordant pairs; n: pairs. {key}", 120)
        ax.set_xlabel(f"SR(tuner) - SR({reference}) [points], 95 % paired interval\n{note}",
                      fontsize=6)  # fmt: skip
    return fig


def headline(t: pd.DataFrame):
    """Mean SR and mean dSR over worlds per system, ours (bars, 95 % bootstrap
    intervals) beside the paper's (hatched bars where the paper states them)."""
    if t is None or t.empty:
        raise ValueError("no headline rows")
    with style.rc_context():
        fig = style.new_figure(style.PANEL_WIDTH * 1.6, style.PANEL_HEIGHT)
        axes = fig.subplots(1, 2)
        x = np.arange(len(t))
        for ax, col, title in ((axes[0], "SR", "mean SR over worlds (%)"),
                               (axes[1], "dSR", "mean dSR over worlds (%)")):  # fmt: skip
            ours = t[f"{col} (%)"].to_numpy(float)
            err = np.vstack(
                [ours - t[f"{col} lo"].to_numpy(float), t[f"{col} hi"].to_numpy(float) - ours]
            ).clip(0.0, None)
            colors = [style.tuner_color(n) for n in t["tuner"]]
            ax.bar(x - 0.2, ours, 0.38, color=colors, yerr=err, capsize=2, label="this study")
            paper = pd.to_numeric(t[f"paper {col} (%)"], errors="coerce").to_numpy(float)
            ok = np.isfinite(paper)
            ax.bar(x[ok] + 0.2, paper[ok], 0.38, color="none", edgecolor=np.array(colors)[ok],
                   hatch="///", label="paper")  # fmt: skip
            tops = ours + err[1]  # the labels sit above the error bars
            for xi, v, top in zip(x - 0.2, ours, tops, strict=True):
                if np.isfinite(v):
                    ax.annotate(f"{v:.1f}", (xi, top), xytext=(0, 2), textcoords="offset points",
                                ha="center", fontsize=6)  # fmt: skip
            if not np.isfinite(ours).any():  # dSR of worlds run at one level only
                ax.text(0.5, 0.5, "needs 2+ levels per world", transform=ax.transAxes,
                        ha="center", va="center", fontsize=7)  # fmt: skip
            for xi, v in zip(x[ok] + 0.2, paper[ok], strict=True):
                ax.annotate(f"{v:.1f}", (xi, v), xytext=(0, 2), textcoords="offset points",
                            ha="center", fontsize=6)  # fmt: skip
            ax.set_xticks(
                x, [s.replace(" NavTuner", "\nNavTuner") for s in t["system"]], fontsize=7
            )
            ax.set_title(title, fontsize=8)
            ax.set_ylim(0, 1.12 * max(np.nanmax(np.append(tops, 0.0)),
                                      np.nanmax(np.append(paper, 0.0)), 1.0))  # fmt: skip
        handles, labels = axes[0].get_legend_handles_labels()
        style.figure_legend(fig, handles, labels)
    return fig


def _tuner_of(name: str) -> str:
    """The tuner preset a training log belongs to, when its folder name says so."""
    for t in sorted(style.TUNERS, key=len, reverse=True):
        if t in name:
            return t
    return name


def save(fig, stem, formats=("png",)) -> list:
    """Write `fig` as stem.<format> for each format; returns the paths."""
    from pathlib import Path

    stem = Path(stem)
    stem.parent.mkdir(parents=True, exist_ok=True)
    out = []
    for fmt in formats:
        path = stem.with_suffix(f".{fmt}")
        fig.savefig(path, format=fmt, dpi=style.DPI, bbox_inches="tight", pad_inches=0.03)
        out.append(path)
    return out
