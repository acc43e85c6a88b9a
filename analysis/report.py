"""The report: every table and figure the data allows, written to one folder with an index.

`build(run_dirs, out, formats)` loads the ledgers, draws what the data
contains, writes each table as CSV and Markdown and each figure in every
requested format, and writes index.md and index.html embedding all of them
with their numbers and the runs' metadata. What cannot be drawn for lack of
data is listed as a note in the index, never an exception.
"""

from __future__ import annotations

import datetime as _dt
import json
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path

import pandas as pd

from analysis import (
    barn,
    by_difficulty,
    figures,
    headline,
    library,
    loading,
    metrics,
    page,
    paired,
    style,
    tables,
    training_seeds,
    value_selection,
)
from navtuner_cli.errors import NavTunerError

FORMATS = ("png", "pdf", "svg")


@dataclass
class Table:
    name: str  # file stem
    title: str
    frame: pd.DataFrame
    digits: int | dict = 1
    caption: str = ""


@dataclass
class Item:
    """One section of the report: a figure and/or tables, with a caption."""

    id: str
    title: str
    caption: str = ""
    figure: str | None = None  # file stem of the figure
    tables: list[Table] = field(default_factory=list)


@dataclass
class Report:
    out: Path
    files: list[Path] = field(default_factory=list)
    items: list[Item] = field(default_factory=list)
    notes: list[str] = field(default_factory=list)  # what could not be drawn, and why
    episodes: int = 0
    errors: int = 0


def parse_formats(text: str | list[str] | tuple[str, ...]) -> tuple[str, ...]:
    parts = text.split(",") if isinstance(text, str) else list(text)
    fmts = tuple(dict.fromkeys(p.strip().lower().lstrip(".") for p in parts if p.strip()))
    bad = [f for f in fmts if f not in FORMATS]
    if not fmts or bad:
        raise NavTunerError(
            f"unknown figure format {(bad or [text])[0]!r}; use {', '.join(FORMATS)}"
        )
    return fmts


def default_out(run_dirs) -> Path:
    first = Path(list(run_dirs)[0])
    return (first.parent if first.is_file() else first) / "report"


def build(
    run_dirs,
    out: Path | str | None = None,
    formats=("png",),
    progress: Callable[[str], None] | None = None,
) -> Report:
    """Load `run_dirs`, write the report into `out` (default: first run dir / report)."""
    run_dirs = [Path(p) for p in ([run_dirs] if isinstance(run_dirs, str | Path) else run_dirs)]
    formats = parse_formats(formats)
    say = progress or (lambda _msg: None)
    say("reading ledgers")
    df = loading.load(run_dirs)
    out = Path(out) if out is not None else default_out(run_dirs)
    out.mkdir(parents=True, exist_ok=True)
    rep = Report(out=out, episodes=len(df), errors=int((df["status"] == "error").sum()))
    rep.notes.extend(df.attrs.get("notes", []))
    ev = metrics.evaluation_rows(df)

    def write_table(t: Table) -> None:
        t.frame.to_csv(out / f"{t.name}.csv", index=False)
        caption = f"\n{t.caption}\n" if t.caption else ""
        (out / f"{t.name}.md").write_text(
            f"**{t.title}**\n\n{tables.to_markdown(t.frame, t.digits)}{caption}"
        )
        rep.files += [out / f"{t.name}.csv", out / f"{t.name}.md"]

    sections: list[tuple[str, Callable[[], tuple[Item, Callable | None]]]] = [
        ("Headline", lambda: _headline(ev)),
        ("Table I", lambda: _table1(df)),
        ("Table II", lambda: _table2(ev)),
        ("Fig. 4", lambda: _fig4(df, run_dirs, rep.notes)),
        ("Fig. 5", lambda: _fig5(ev)),
        ("Fig. 6", lambda: _fig67(ev, 6, "path_length", "path length")),
        ("Fig. 7", lambda: _fig67(ev, 7, "time", "traversal time")),
        ("Fig. 8", lambda: _fig8(ev)),
        ("Paired vs DV", lambda: _paired(ev)),
        ("Paired vs the best fixed setting", lambda: _paired_best_fixed(ev)),
        ("Training seeds", lambda: _training_seeds(ev)),
        ("Headroom", lambda: _headroom(df)),
        ("Headroom predictability", lambda: _predictability(df)),
        ("Library choices", lambda: _library_choices(df)),
        ("Difficulty", lambda: _difficulty(ev)),
        ("BARN", lambda: _barn(df, run_dirs)),
        ("BARN paths", lambda: _barn_paths(df, run_dirs)),
        ("BARN difficulty", lambda: _barn_difficulty(df)),
        ("DQN training", lambda: _training(run_dirs, rep.notes)),
        ("Greedy learning curves", lambda: _greedy(run_dirs, rep.notes)),
        ("Static search", lambda: _static_search(df, run_dirs, rep.notes)),
    ]
    for label, make in sections:
        say(f"drawing {label}")
        try:
            item, draw = make()
            if item is None:  # an optional section whose data is simply not there
                continue
            fig = draw() if draw is not None else None
        except (ValueError, NavTunerError) as exc:  # the data cannot make this one
            rep.notes.append(f"{label}: not drawn ({exc})")
            continue
        if fig is not None:
            rep.files += figures.save(fig, out / item.figure, formats)
        for t in item.tables:
            write_table(t)
        rep.items.append(item)

    say("writing index")
    counts = tables.episode_counts(df)
    errs = tables.error_table(df)
    write_table(Table("episode_counts", "Episodes per cell", counts, 3))
    write_table(Table("errors", "Error episodes", errs, 3))
    meta = loading.run_metadata(run_dirs)
    for m in meta:
        if not m["config"]:
            rep.notes.append(f"run {m['run']}: no config.yaml")
    _write_index(rep, formats, meta, counts, errs)
    return rep


# --- sections: each returns (Item, draw function or None), or raises ValueError -------------


def _table1(df):
    sens = tables.sensitivity(df)
    if sens.empty:
        raise ValueError("no single-parameter sweep (a param.* column varying at fixed rho)")
    item = Item(
        "table1",
        "Table I: sensitivity to the swept parameters",
        "Per obstacle spacing rho: dSR = SR(best value) - SR(worst value); dPL = mean path "
        "length over successes of the worst value minus the best value's. Best: highest SR, "
        "ties by shorter mean path, then shorter mean time; worst: the mirror. p: chi-square "
        "test that all values share one success rate (best minus worst of several noisy "
        "rates is large even when the parameter does nothing). The long table adds the "
        "values, both SRs, the PL span (max - min of the per-value mean PL) and the episode "
        "count.",
        tables=[
            Table("table1_sensitivity", "Table I", tables.sensitivity_wide(sens), 2),
            Table("table1_sensitivity_long", "Table I (all columns)", sens, 3),
        ],
    )
    return item, None


def _digits(frame: pd.DataFrame, default: int, some: dict) -> dict:
    return {**dict.fromkeys(frame.columns, default), **some}


def _headline(ev):
    t = headline.headline(ev) if len(ev) else None
    if t is None:  # no DV and NavTuner on shared problems: not a study run
        return None, None
    item = Item(
        "headline",
        "Headline: egoTEB vs the 2D and 7D NavTuner, beside the paper",
        f"Mean over the {int(t['scenes'].iloc[0])} scenes (worlds, the maze per wall layout) of "
        "each system's mean SR over the obstacle levels, and of its dSR (max - min SR over the "
        "levels), in %. lo / hi: 95 % paired bootstrap intervals (seeds resampled within each "
        "cell, every system on the same problems; for dSR, whose resampled max - min is "
        "biased up, the union of the percentile and basic intervals). SR - DV and dSR - DV: "
        "the differences from "
        "egoTEB with their bootstrap intervals; p McNemar: exact test on all pooled pairs; "
        "p dSR: two-sided bootstrap. "
        + (
            "Paper: SR 85.2 -> 96.3 %, dSR 19.5 -> 3.5 % (7D), dSR 6 % (2D). "
            if t.attrs.get("like_paper")
            else "The paper's numbers (means over its five scenes) are left out beside this mean over "
            f"{int(t['scenes'].iloc[0])}. "
        )
        + (
            ""
            if t.attrs.get("has_dsr")
            else "dSR is left out: every scene was run at one obstacle level only. "
        )
        + "".join(f"The {s} here is {n}. " for s, n in zip(t["system"], t["tuner"], strict=True)
                  if s.endswith("NavTuner")).rstrip(),
        figure="headline",
        tables=[
            Table(
                "headline", "Headline", t, _digits(t, 1, {"p McNemar": 3, "p dSR (bootstrap)": 3})
            )
        ],
    )
    return item, lambda: figures.headline(t)


def _table2(ev):
    lay = tables.layout_success(ev) if len(ev) else None
    if lay is None:
        raise ValueError("needs maze runs on layout 0 and on another layout at a common level")
    wide, long = lay
    shown = wide.rename(columns=lambda t: style.tuner_style(t).short).reset_index()
    pairs = headline.table2_paired(ev, fraction=wide.attrs["fraction"])
    item = Item(
        "table2",
        "Table II: maze success rate (%), same vs different wall layout",
        f"Obstacle level {wide.attrs['fraction']:.0%} of the maximum "
        f"({wide.attrs['placed']:.0f} obstacles placed on average). 'same' is the training "
        "layout 0, 'different' every other layout.",
        tables=[
            Table("table2_layouts", "Table II", shown, 1),
            Table("table2_layouts_long", "Table II (counts)", tables.display(long), 3),
            *(
                [
                    Table(
                        "table2_paired",
                        "Table II with intervals and paired tests vs DV",
                        tables.display(pairs),
                        _digits(pairs, 1, {"p McNemar": 3}),
                    )
                ]
                if pairs is not None
                else []
            ),
        ],
    )
    return item, None


def _fig4(df, run_dirs, notes):
    files = loading.find_files(run_dirs, value_selection.FILENAME)
    table, source = None, None
    for path in files:
        try:
            table, source = value_selection.read(path), str(path)
            break
        except NavTunerError as exc:
            notes.append(f"Fig. 4: skipped {exc}")
    if table is None:
        if not metrics.swept_parameters(df):
            raise ValueError("no best_values.json and no parameter sweep in the data")
        table, source = value_selection.build(df), "selected from the loaded sweep episodes"
    elif len(files) > 1:
        notes.append(f"Fig. 4: several best_values.json found; drew {source}")
    best = pd.DataFrame(
        [
            {"parameter": name, "rho": r, "best": v}
            for name, e in table["parameters"].items()
            for r, v in zip(table["rhos"], e["best"], strict=True)
        ]
    )
    item = Item(
        "fig4",
        "Fig. 4: best parameter value vs obstacle spacing",
        f"Source: {source}.",
        figure="fig4_best_values",
        tables=[
            Table("fig4_best_values", "Best values", best, 3),
            Table("fig4_candidates", "Candidates", value_selection.candidates_frame(table), 3),
        ],
    )
    return item, lambda: figures.best_values(table)


def _require_eval(ev):
    if ev.empty:
        raise ValueError("no evaluation episodes (tuner comparisons)")


def _fig5(ev):
    _require_eval(ev)
    stats = tables.success_table(ev)
    delta = tables.delta_table(stats)
    pct = {"SR (%)": "sr", "SR lo (%)": "sr_lo", "SR hi (%)": "sr_hi"}
    shown = stats.assign(**{k: 100 * stats[v] for k, v in pct.items()}).drop(
        columns=[*pct.values()]
    )
    item = Item(
        "fig5",
        "Fig. 5: success rate vs obstacle quantity, and dSR",
        "Top: SR per obstacle level with 95 % Wilson intervals; x is the level's mean number of "
        "obstacles placed. Bottom: dSR = max - min SR across the levels of a world.",
        figure="fig5_success_rate",
        tables=[
            Table("fig5_success_rates", "Success rates per cell", tables.display(shown), 1),
            Table("fig5_delta_sr", "dSR per world and tuner", tables.display(delta), 1),
            Table(
                "summary", "Mean over worlds per tuner", tables.display(tables.summary(delta)), 1
            ),
        ],
    )
    return item, lambda: figures.success_rate(ev)


def _fig67(ev, num: int, metric: str, title: str):
    _require_eval(ev)
    shown = []
    if num == 6:  # the common-success numbers of both figures, listed once
        shown = [
            Table(
                "fig6_common", "Common-success means", tables.display(figures.common_table(ev)), 2
            )
        ]
    item = Item(
        f"fig{num}",
        f"Fig. {num}: {title} vs obstacle quantity",
        "Top rows: mean over each method's successful runs. Bottom rows: mean over the runs "
        "every method of that world completed (same world, layout, level and seed).",
        figure=f"fig{num}_{metric}",
        tables=shown,
    )
    return item, lambda: figures.path_metric(ev, metric)


def _fig8(ev):
    _require_eval(ev)
    item = Item(
        "fig8",
        "Fig. 8: egoTEB vs 2D vs 7D NavTuner",
        "Tall pale bars: SR averaged over the obstacle levels of a world; dark bars: dSR. "
        "M/C/S/O: Maze, Campus, Sector, Office.",
        figure="fig8_navtuner",
        tables=[
            Table("fig8_navtuner", "Fig. 8 numbers", tables.display(figures.navtuner_table(ev)), 1)
        ],
    )
    return item, lambda: figures.navtuner(ev)


# Counts print without decimals in the paired tables (their rates: points, one decimal).
_COUNTS = {"n_pairs": 0, "tuner_only": 0, "dv_only": 0, "reference_only": 0}


def _paired(ev):
    _require_eval(ev)
    t = paired.paired_vs_dv(ev)
    item = Item(
        "paired",
        "Paired comparison with DV on shared seeds",
        "Every tuner against the fixed defaults on the navigation problems both ran (same "
        "world, layout, level, spacing and seed), per cell and pooled per scene ('all'). "
        "Rates and differences in percentage points. diff = sr_tuner - sr_dv, with diff_lo .. diff_hi its 95 % "
        "Bonett-Price interval for paired proportions; p_mcnemar: exact McNemar test on the "
        "discordant pairs (tuner_only, dv_only); mdd: the smallest difference these pairs "
        "detect with 80 % power at alpha 0.05, given their discordance. An interval around 0 "
        "is evidence of 'no difference' only as far as mdd is small. The figure shows every "
        f"row up to {figures.FOREST_MAX_ROWS}, else the pooled ('all') rows; the table has all.",
        figure="paired_vs_dv",
        tables=[Table("paired_vs_dv", "Paired vs DV", paired.in_points(t), _digits(t, 1, _COUNTS))],
    )
    return item, lambda: figures.paired_forest(t)


def _paired_best_fixed(ev):
    _require_eval(ev)
    t = paired.paired_vs_best_fixed(ev)
    settings = t.attrs["settings"]
    if settings == [metrics.FIXED_PRESET]:
        among = ("DV is the only fixed setting in these runs, so it is the reference "
                 "throughout and the table repeats Paired vs DV for the tuners that are not "
                 "fixed settings.")  # fmt: skip
    else:
        among = f"Fixed settings considered: {', '.join(style.tuner_label(n) for n in settings)}."
    item = Item(
        "paired_best_fixed",
        "Paired comparison with the best fixed setting on shared seeds",
        "Every tuner that is not a fixed setting against the best fixed setting (DV, the "
        "fixed tuner at its defaults, or a fixed preset such as a static search's best "
        "setting or a 7D policy's most held setting), on the problems both ran. Per cell the "
        "reference is the fixed setting with the highest SR in that cell (ties to DV); the "
        "pooled row of a scene ('all') pairs with the one fixed setting with the highest SR "
        "over the scene's levels. `reference` names it, `sr_reference_cell` is its SR over "
        "all its problems of the cell, `sr_reference` over the pairs. The reference is chosen "
        "on the same seeds it is tested on, which favours it: a positive diff here is a "
        "conservative finding for the tuner, a negative one partly the selection's luck. "
        "Columns otherwise as in Paired vs DV (tuner_only, reference_only: the discordant "
        f"pairs). {among} The figure shows every row up to {figures.FOREST_MAX_ROWS}, else "
        "the pooled ('all') rows.",
        figure="paired_vs_best_fixed",
        tables=[
            Table(
                "paired_vs_best_fixed",
                "Paired vs the best fixed setting",
                paired.in_points(t),
                _digits(t, 1, _COUNTS),
            )
        ],
    )
    return item, lambda: figures.paired_forest(t, reference="best fixed")


_TRAINING_SEEDS_CAPTION = (
    "A group is a preset X with its trainings X_s<k> on other training seeds, all evaluated "
    "on the same problems. Per scene (pooled over its levels) and over all scenes "
    f"('{training_seeds.ALL_SCENES}'): each training's SR and its paired diff from DV and "
    "from the best fixed setting (`reference`: the one fixed setting with the highest SR "
    "over that scope, as in the pooled rows of the best-fixed comparison), with 95 % "
    "Bonett-Price intervals and exact McNemar p. The 'mean of k trainings' row averages the "
    "k SRs and diffs; its interval is a t-interval over the k per-training diffs (df = k - "
    "1), which holds the training-to-training variation. With k = 3 it is wide by "
    "construction (t = 4.30 for 2 degrees of freedom, against 1.96). It is conditional on "
    "these evaluation problems: every training ran the same ones, so their sampling is not "
    "in it, and where the trainings agree it can be narrower than one training's own "
    "interval. above_dv / above_ref: per training 'yes' when its diff is positive with "
    "p < 0.05; in the mean row, how many trainings of the group are."
)


def _training_seeds(ev):
    _require_eval(ev)
    t = training_seeds.spread(ev)
    found = training_seeds.groups(ev["tuner"].unique())
    names = ", ".join(f"{g} ({', '.join(m)})" for g, m in found.items())
    digits = _digits(t, 1, _COUNTS)
    item = Item(
        "training_seeds",
        "Training seeds: the spread over trainings of one preset",
        f"Groups: {names}. {_TRAINING_SEEDS_CAPTION}",
        tables=[Table("training_seeds", "Training seeds", paired.in_points(t), digits)],
    )
    return item, None


def _headroom(df):
    h = paired.headroom(df)
    shown = h.copy()
    for col in (
        "sr_dv",
        "sr_best_config",
        "sr_best_of_k",
        "gain_best_of_k",
        "all_agree",
        "noise_flip",
    ):
        shown[col] = 100 * shown[col]
    noise = bool((h["noise_n"] > 0).any())
    if not noise:
        shown = shown.drop(columns=["noise_config", "noise_n", "noise_flip"])
    shown = shown.rename(columns={
        "sr_dv": "SR DV (%)", "best_config": "best single", "sr_best_config": "SR best single (%)",
        "sr_best_of_k": "best-of-K (%)", "gain_best_of_k": "best-of-K - best single (points)",
        "all_agree": "all agree (%)", "noise_config": "noise floor of", "noise_n": "noise n",
        "noise_flip": "noise floor: flips (%)",
    })  # fmt: skip
    floor = (
        "The noise floor is the share of problems whose outcome flipped when the named "
        "setting ran them again with its start moved by a tiny amount (a run at another "
        "world.start_jitter): a best-of-K gain no larger than it is what chance alone gives."
        if noise
        else "No setting ran its problems twice with a perturbed start, so no noise floor is "
        "shown: run the best single one again with world.start_jitter=0.0001 (0.1 mm) on the "
        "same seeds to measure it."
    )
    item = Item(
        "headroom",
        "Headroom: the best fixed configuration per episode, in hindsight",
        "For the fixed configurations run on the same problems (K of them per cell): DV's SR, "
        "the best single configuration's, and best-of-K, the share of problems that at least "
        "one configuration solved. Best-of-K is what a per-episode chooser among those K could "
        "reach at most; 'all agree' is the share of problems where every configuration had the "
        "same outcome (where choosing cannot matter). " + floor,
        tables=[Table("headroom", "Headroom", shown, 1)],
    )
    return item, None


def _predictability(df):
    try:
        s, _ = library.success_matrix(df)
    except ValueError:
        return None, None  # no fixed settings on shared problems: the Headroom note says so
    if s.shape[1] < 2:
        return None, None
    t = library.predictability(df)
    feats = ", ".join(f.removeprefix("difficulty.") for f in t.attrs["features"])
    item = Item(
        "headroom_predictability",
        "Headroom predictability: do a problem's own measurements say which setting solves it?",
        "On the problems every fixed setting finished (pooled over the cells): first, whether "
        "the best single setting succeeds; then, for each other setting, on the problems where "
        "exactly one of it and the best succeeds (where choosing matters), whether it is that "
        "one. auc: out-of-fold (5 folds) AUC of an L2-penalised logistic regression on the "
        f"problem's measurements ({feats}); auc_se: its Hanley-McNeil standard error. 0.5 is "
        "no information. The measurements describe the whole problem, more than a robot "
        "senses at its start: an AUC near 0.5 here leaves a chooser reading the first "
        "observation little to learn.",
        tables=[Table("headroom_predictability", "Headroom predictability", t, 3)],
    )
    return item, None


def _library_choices(df):
    if "member" not in df or not df["member"].notna().any():
        return None, None  # no tuner that picks library members: nothing to say
    t = library.choices(metrics.evaluation_rows(df))
    shown = t.copy()
    names = {}
    for col in shown.columns:
        if col in ("tuner", "scene", "level", "n"):
            continue
        shown[col] = 100 * shown[col]  # fractions -> %
        member = col.removeprefix("sr ")
        names[col] = f"SR when {member} held (%)" if col.startswith("sr ") else f"{col} held (%)"
    shown = shown.rename(columns=names)
    tabs = [Table("library_choices", "Library choices", shown, 1)]
    caption = (
        "Per tuner that picks library members, scene and level: the share of its episodes "
        "that held each member (a chooser: the member picked at the first decision; a DQN "
        "over members: the one it held for most decisions) and the success rate of those "
        "episodes (sr <member>). Empty cells: the member was never held there."
    )
    if "member_decisions" in df and df["member_decisions"].notna().any():
        dec = library.decisions(metrics.evaluation_rows(df))
        shown = dec.copy()
        for col in shown.columns:
            if col not in ("tuner", "scene", "level", "n"):
                shown[col] = 100 * shown[col]
        shown = shown.rename(columns={c: f"{c} (%)" for c in shown.columns
                                      if c not in ("tuner", "scene", "level", "n")})  # fmt: skip
        tabs.append(Table("library_decisions", "Decisions per member", shown, 1))
        caption += (
            " Decisions per member, for a tuner that re-decides every 2 s: the share of all "
            "its decisions that held each member, the share of episodes that left member 0 "
            "at least once (switched), and the SR of those and of the episodes that held "
            "member 0 throughout."
        )
    item = Item(
        "library_choices",
        "Library choices: which member each tuner held, and how those episodes ended",
        caption,
        tables=tabs,
    )
    return item, None


def _difficulty(ev):
    _require_eval(ev)
    means = by_difficulty.means_table(ev)
    corr = by_difficulty.correlations(ev)
    corr["p"] = [f"{v:.2g}" if v == v else "" for v in corr["p"]]  # tiny p-values stay readable
    item = Item(
        "difficulty",
        "Success rate vs world difficulty (BARN metrics)",
        "SR in quantile bins (at most 5) of obstacles placed and of each BARN metric "
        "(Perille et al. 2020), along each episode's reference path: closest obstacle = mean "
        "distance to the nearest obstacle; average visibility = mean ray length over 360 deg, "
        "capped at 5.5 m; dispersion = open/blocked alternations of 3 m rays around a point; "
        "characteristic dimension = narrowest line through a point between obstacles; "
        "tortuosity = path length / start-goal distance. Points at the bin's mean value, "
        "95 % Wilson intervals. r_pb: episode-level point-biserial correlation of success "
        "with the value, p: two-sided test that it is zero.",
        figure="difficulty_success",
        tables=[
            Table(
                "difficulty_means",
                "Difficulty means per world and level",
                means,
                {"worlds": 0, "level": 2, "placed": 1},
            ),
            Table(
                "difficulty_correlation",
                "Success vs difficulty",
                corr,
                {"n": 0, "SR (%)": 1, "r_pb": 3},
            ),
        ],
    )
    return item, lambda: by_difficulty.figure(ev)


_BARN_COUNTS = {"runs": 0, "worlds": 0, "tuner_only": 0, "reference_only": 0,
                "worlds_better": 0, "worlds_worse": 0}  # fmt: skip


def _barn_digits(t) -> dict:
    """Counts as integers, scores to 3 places, rates and differences in points to 1."""
    scores = ("score_tuner", "score_reference", "score_diff", "score_lo", "score_hi")
    return _digits(t, 1, {**_BARN_COUNTS, **dict.fromkeys(scores, 3)})


def _has_barn(df) -> bool:
    return "barn_score" in df and bool(df["barn_score"].notna().any())


def _barn(df, run_dirs):
    if not _has_barn(df):
        return None, None  # no BARN runs: not a BARN report
    summary = barn.summary_with_published(df)
    vs_dv = barn.barn_paired(df, metrics.FIXED_PRESET)
    vs_best = barn.barn_paired(df, None)
    best = ", ".join(
        f"{r}: {style.tuner_label(t)}" for r, t in barn.best_fixed(barn.runs_table(df)).items()
    )
    paired_caption = (
        "Per robot, on the runs both finished (same world, same seed): per run, success "
        "rates and their difference in percentage points with its 95 % paired interval, "
        "exact McNemar p on the discordant runs (tuner_only, reference_only) and mdd, the "
        "smallest difference these runs detect with 80 % power; per world, the mean BARN "
        "score over the worlds, the mean of the per-world differences with its 95 % t "
        "interval, the Wilcoxon signed-rank p and the worlds better / worse."
    )
    item = Item(
        "barn",
        "BARN: the benchmark's table and every tuner paired",
        "BARN's test (docs/barn.md): per world, over its runs, the mean score "
        "(success x OT / clip(AT, 2 OT, 8 OT), OT = reference length / 2 m/s), the success, "
        "collision and timeout rates and the mean time of the successes [s]; then each "
        "averaged over the worlds. The last row is the published DWA baseline, another robot "
        "(a Jackal at up to 2 m/s) in another simulator (Gazebo): a reference, not a pair. "
        f"Best fixed setting (highest mean score among the fixed and static tuners, chosen on "
        f"these runs, so in hindsight): {best}. " + paired_caption,
        figure=None,
        tables=[
            Table(
                "barn_table",
                "BARN table",
                summary,
                {**dict.fromkeys(summary.columns, 3), "worlds": 0, "runs": 0, "time": 2},
            ),  # fmt: skip
            Table(
                "barn_paired_vs_dv",
                "BARN, paired vs DV",
                paired.in_points(vs_dv),
                _barn_digits(vs_dv),
            ),
            Table(
                "barn_paired_vs_best_fixed",
                "BARN, paired vs the best fixed setting",
                paired.in_points(vs_best),
                _barn_digits(vs_best),
            ),
        ],
    )
    return item, None


def _barn_shown(df) -> list[str]:
    """DV, then the tuner with the best mean BARN score (the paths and difficulty figures)."""
    runs = barn.runs_table(df)
    score = runs.groupby("tuner")["barn_score"].mean().sort_values(ascending=False, kind="stable")
    shown = [metrics.FIXED_PRESET] if metrics.FIXED_PRESET in score.index else []
    shown += [t for t in score.index if t not in shown][:1]
    return shown


def _barn_paths(df, run_dirs):
    if not _has_barn(df):
        return None, None
    shown = _barn_shown(df)
    fig = barn.paths_figure(df, run_dirs, shown)
    if fig is None:
        raise ValueError(
            "the ledgers hold no driven paths (episode.record_trace off, or archived tables)"
        )
    item = Item(
        "barn_paths",
        "BARN: driven paths in three test worlds",
        f"The paths of {' and '.join(style.tuner_label(t) for t in shown)} on the first seed of "
        f"three test worlds: the lowest, middle and highest mean score of {style.tuner_label(shown[0])}. "
        "Cylinders as BARN places them; the robot senses them, its map is empty.",
        figure="barn_paths",
    )
    return item, lambda: fig


def _barn_difficulty(df):
    if not _has_barn(df):
        return None, None
    table = barn.score_vs_difficulty(df, _barn_shown(df))
    item = Item(
        "barn_difficulty",
        "BARN: score per world vs the world's difficulty",
        "Each point one test world: the mean BARN score of its runs against the BARN "
        "difficulty metrics along its reference path (Perille et al. 2020; see Difficulty).",
        figure="barn_difficulty",
        tables=[Table("barn_worlds", "BARN score per world", table, 3)],
    )
    return item, lambda: barn.difficulty_figure(table)


def _training(run_dirs, notes):
    # Supervised trainings write train_log.csv too (per epoch): not DQN logs.
    paths = [p for p in loading.find_files(run_dirs, "train_log.csv") if not _is_epoch_log(p)]
    if not paths:
        raise ValueError("no DQN train_log.csv under the run directories")
    logs: dict[str, pd.DataFrame] = {}
    for p in paths:
        try:
            log = loading.read_train_log(p)
        except NavTunerError as exc:
            notes.append(f"DQN training: skipped {exc}")
            continue
        if log.empty:
            notes.append(f"DQN training: skipped empty {p}")
            continue
        logs[_log_name(p, run_dirs)] = log
    if not logs:
        raise ValueError("no readable training log")
    last = pd.DataFrame(
        [
            {
                "model": name,
                "rollouts": int(log["rollout"].max()),
                "final SR window (%)": 100 * float(log["sr_window"].iloc[-1]),
                "final epsilon": float(log["epsilon"].iloc[-1]),
                "mean return, last 10 %": float(
                    log["return"].iloc[-max(1, len(log) // 10) :].mean()
                ),
            }
            for name, log in logs.items()
        ]
    )
    item = Item(
        "training",
        "DQN training curves",
        "Return per rollout, success rate over the logged window, epsilon and TD loss (empty "
        "before learning starts).",
        figure="dqn_training",
        tables=[Table("dqn_training", "Training summary", last, 2)],
    )
    return item, lambda: figures.training(logs)


def _is_epoch_log(path: Path) -> bool:
    """A supervised training's log (its first column is `epoch`)."""
    try:
        with open(path) as fh:
            return fh.readline().split(",", 1)[0].strip() == "epoch"
    except (OSError, UnicodeDecodeError):
        return False


def _greedy(run_dirs, notes):
    from navtuner_cli.runfolder import EVAL_LOG
    from navtuner_cli.runfolder import EVAL_REFERENCE_FILE as REFERENCE_FILE

    curves = {}
    for p in loading.find_files(run_dirs, EVAL_LOG):
        try:
            log = loading.read_eval_log(p)
            ref = loading.read_eval_log(p.parent / REFERENCE_FILE, reference=True)
        except NavTunerError as exc:
            notes.append(f"Greedy learning curves: skipped {exc}")
            continue
        curves[_log_name(p, run_dirs)] = (log, ref)
    if not curves:
        raise ValueError("no eval_log.csv (greedy snapshots evaluated) under the run directories")
    rows = []
    for name, (log, ref) in curves.items():
        dv = ref[ref["dv"] == 1]
        best = ref[ref["best"] == 1]
        peak = log.loc[log["sr"].idxmax()]
        rows.append({
            "model": name,
            "episodes per point": int(log["episodes"].max()),
            "first SR (%)": 100 * float(log["sr"].iloc[0]),
            "peak SR (%)": 100 * float(peak["sr"]),
            "at rollout": int(peak["rollout"]),
            "final SR (%)": 100 * float(log["sr"].iloc[-1]),
            "final rollout": int(log["rollout"].iloc[-1]),
            "DV SR (%)": 100 * float(dv["sr"].iloc[0]) if len(dv) else float("nan"),
            "best fixed": best["config"].iloc[0] if len(best) else "",
            "best fixed SR (%)": 100 * float(best["sr"].iloc[0]) if len(best) else float("nan"),
        })  # fmt: skip
    item = Item(
        "greedy",
        "Greedy learning curves (held-out training-distribution episodes)",
        "Each point: the greedy policy saved after that many training rollouts, run on the same "
        "held-out episodes (training maze, non-uniform clutter at 100 %, seeds disjoint from "
        "training), with 95 % Wilson bars; dashed: DV, dotted: the best fixed configuration of "
        "d_LA {1.5, 3} m x f_GP {0.5, 1} Hz on the same episodes.",
        figure="greedy_curves",
        tables=[Table("greedy_curves", "Greedy learning curves", pd.DataFrame(rows), 1)],
    )
    return item, lambda: figures.greedy_curves(curves)


def _static_search(df, run_dirs, notes):
    from analysis import static
    from navtuner_cli.policy import static_best

    pairs = []
    if "static" in set(df["tuner_kind"].dropna()):
        # Every tuner against DV and BV, and against each static setting: an online
        # tuner is worth its cost only if it beats the best fixed setting too.
        statics = sorted(set(df.loc[df["tuner_kind"] == "static", "tuner"].dropna()))
        for baseline in ("fixed", "oracle", *statics):
            try:
                frame = static.paired(df, baseline)
            except ValueError:
                continue
            pairs.append(
                Table(f"static_paired_vs_{baseline}", f"Paired against {baseline}", frame,
                      {"pairs": 0, "only tuner": 0, "only baseline": 0},
                      "only tuner / only baseline: the problems only one of the two solved; exact "
                      "McNemar p; 95 % Bonett-Price interval on the paired difference, in points.")
            )  # fmt: skip
    files = loading.find_files(run_dirs, static_best.FILENAME)
    entries, frames, sources = [], [], []
    for path in files:
        try:
            table = static_best.read(path)
            trials = pd.read_csv(path.parent / static.TRIALS_FILE)
        except (NavTunerError, OSError, ValueError) as exc:
            notes.append(f"Static search: skipped {path}: {exc}")
            continue
        if len(files) > 1:  # several searches: name each study by its search too
            name = table.get("name") or path.parent.name
            table = {**table, "entries": [{**e, "study": f"{name}/{e['study']}"}
                                          for e in table["entries"]]}  # fmt: skip
            trials = trials.assign(study=[f"{name}/{x}" for x in trials["study"]])
        entries += table["entries"]
        frames.append(trials)
        sources.append(str(path))
    if entries:
        table, trials = {"entries": entries}, pd.concat(frames, ignore_index=True)
        item = Item(
            "static",
            "Best static parameters (Bayesian optimisation)",
            f"Source: {', '.join(sources)}. Left: success rate of every trial on the training "
            "seeds, the best so far (SPL breaks ties) and DV; right: PED-ANOVA importance of "
            "each parameter (optuna's measure of how much it decides reaching the best 10 % of "
            "trials).",
            figure="static_search",
            tables=[Table("static_best", "Best static settings", static.best_table(table), 3)]
            + pairs,
        )
        return item, lambda: static.search_figure(table, trials)
    if pairs:
        caption = "Static tuners against the baselines on the same seeds."
        return Item("static", "Best static parameters, held out", caption, tables=pairs), None
    if files:
        raise ValueError("no readable static_best.json")
    return None, None  # no static search in these runs: nothing to say


def _log_name(path: Path, run_dirs) -> str:
    for root in run_dirs:
        root = root if root.is_dir() else root.parent
        try:
            rel = path.parent.relative_to(root)
        except ValueError:
            continue
        return f"{root.resolve().name}/{rel.as_posix()}" if str(rel) != "." else root.resolve().name
    return path.parent.name


# --- index writing ----------------------------------------------------------------------------


def _figure_file(stem: str, formats) -> str:
    for fmt in ("png", "svg", "pdf"):
        if fmt in formats:
            return f"{stem}.{fmt}"
    return f"{stem}.{formats[0]}"


RUNS_PAGE = "runs"  # runs.md / runs.html: every run's meta and config.yaml


def _write_index(rep: Report, formats, meta, counts, errs) -> None:
    now = _dt.datetime.now().isoformat(timespec="seconds")
    blocks = _index_blocks(rep, formats, meta, counts, errs, now)
    (rep.out / "index.md").write_text(page.to_markdown(blocks))
    (rep.out / "index.html").write_text(page.to_html(blocks, "NavTuner report", _CSS))
    runs = _runs_blocks(meta)
    (rep.out / f"{RUNS_PAGE}.md").write_text(page.to_markdown(runs))
    (rep.out / f"{RUNS_PAGE}.html").write_text(page.to_html(runs, "NavTuner report: runs", _CSS))
    rep.files += [rep.out / "index.md", rep.out / "index.html",
                  rep.out / f"{RUNS_PAGE}.md", rep.out / f"{RUNS_PAGE}.html"]  # fmt: skip


def _runs_blocks(meta) -> list:
    """The runs page: per ledger its path, meta and resolved config.yaml."""
    P = page
    blocks = [P.Heading(1, "Runs of the report"),
              P.Paragraph(P.text(f"{len(meta)} ledger(s); each with its meta.json and the "
                                 "config.yaml its episodes ran with."))]  # fmt: skip
    for m in meta:
        info = m.get("meta") or {}
        extra = {k: v for k, v in info.items() if k not in {"code_version", "created", "command"}}
        blocks.append(
            P.RunLine(
                run=m["run"],
                path=m["path"],
                code_version=str(info.get("code_version", "unknown")),
                created=str(info.get("created", "unknown")),
                command=str(info["command"]) if info.get("command") else "",
                extra=json.dumps(extra, default=str) if extra else "",
                extra_pretty=json.dumps(extra, indent=1, default=str) if extra else "",
                config=m["config"] or "",
            )
        )
    return blocks


def _index_blocks(rep: Report, formats, meta, counts, errs, now: str) -> list:
    """The index page as blocks: header, notes, every item, the runs, counts, errors."""
    P = page
    blocks = [
        P.Heading(1, "NavTuner report"),
        P.Paragraph(P.text(f"Generated {now} from {len(meta)} ledger(s): {rep.episodes} "
                           f"episodes, {rep.errors} error episodes.")),
    ]  # fmt: skip
    toc = [("Not drawn / notes", "notes")] if rep.notes else []
    toc += [(item.title, item.id) for item in rep.items]
    toc += [("Runs", "runs"), ("Episodes per cell", "counts"), ("Error episodes", "errors")]
    blocks += [P.Heading(2, "Contents"), P.Toc(toc)]
    if rep.notes:
        blocks += [P.Heading(2, "Not drawn / notes", id="notes"), P.Bullets(list(rep.notes))]
    for item in rep.items:
        blocks.append(P.Heading(2, item.title, id=item.id))
        if item.figure:
            f = _figure_file(item.figure, formats)
            others = [f"{item.figure}.{x}" for x in formats if f"{item.figure}.{x}" != f]
            blocks.append((P.FileLink if f.endswith(".pdf") else P.Figure)(f, item.title))
            if others:
                links = [p for o in others for p in (", ", ("link", o, o))][1:]
                blocks.append(P.Paragraph(P.text("Also: ", *links)))
        if item.caption:
            blocks.append(P.Paragraph(P.text(item.caption), css="caption"))
        blocks += [P.TableBlock(t.title, f"{t.name}.csv", t.frame, t.digits) for t in item.tables]
    runs = pd.DataFrame(
        {"run": [m["run"] for m in meta],
         "created": [str((m.get("meta") or {}).get("created", "")) for m in meta],
         "command": [str((m.get("meta") or {}).get("command", "")) for m in meta]}
    )  # fmt: skip
    blocks += [
        P.Heading(2, "Runs", id="runs"),
        P.Paragraph(P.text(f"{len(meta)} ledger(s); their meta and config.yaml dumps: ",
                           ("link", f"{RUNS_PAGE}.md", f"{RUNS_PAGE}.md"), " / ",
                           ("link", f"{RUNS_PAGE}.html", f"{RUNS_PAGE}.html"), ".")),
        P.Frame(runs, 3),
    ]  # fmt: skip
    blocks += [
        P.Heading(
            2,
            P.text("Episodes per cell (", ("link", "csv", "episode_counts.csv"), ")"),
            id="counts",
        ),
        P.Frame(counts, 3),
        P.Heading(
            2,
            P.text(f"Error episodes: {len(errs)} (", ("link", "csv", "errors.csv"), ")"),
            id="errors",
        ),
    ]
    shown = errs.head(100)
    if len(errs):
        blocks.append(P.Frame(shown, 3))
        if len(errs) > len(shown):
            blocks.append(P.Paragraph(P.text(f"(first {len(shown)} shown)")))
    return blocks


_CSS = (
    "body{font-family:sans-serif;max-width:1100px;margin:2em auto;padding:0 1em;color:#222}"
    "table{border-collapse:collapse;font-size:13px;margin:.5em 0}"
    "td,th{border:1px solid #ccc;padding:2px 6px;text-align:right}"
    "th{background:#f3f3f3}img{max-width:100%}.caption{color:#555}"
    "pre{background:#f7f7f7;padding:.5em;overflow-x:auto;font-size:12px}"
    ".scroll{overflow-x:auto;max-width:100%}"
)
