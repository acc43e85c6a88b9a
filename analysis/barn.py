"""BARN's results table (docs/barn.md) from an episode DataFrame (`analysis.load`).

As the BARN Challenge reports a test: per world, over its runs, the mean score,
the success, collision and timeout rates and the mean time (AT, the run's clock)
of the successful runs; then each of those averaged over the worlds (the time over
the worlds with at least one success). Only finished BARN episodes count (those
with a score); a run ended as `stuck` (episode.no_progress_timeout, off for BARN by
default) counts as a timeout, the other way of not arriving in time.
"""

from __future__ import annotations

import math

import numpy as np
import pandas as pd

from analysis.metrics import finished

WORLD_COLUMNS = ("runs", "score", "success", "collision", "timeout", "time")


def _barn_runs(df: pd.DataFrame) -> pd.DataFrame:
    d = finished(df)
    return d[d["barn_score"].notna()]


def barn_worlds(df: pd.DataFrame, by=("tuner",)) -> pd.DataFrame:
    """One row per (`by`..., world_index): runs, score (mean), success, collision and
    timeout (rates, 0..1) and time (mean AT of the successes [s], NaN without any)."""
    by = [by] if isinstance(by, str) else list(by)
    d = _barn_runs(df)
    keys = [*by, "world_index"]
    d = d.assign(
        success=(d["outcome"] == "success").astype(float),
        collision=(d["outcome"] == "collision").astype(float),
        timeout=d["outcome"].isin(["timeout", "stuck"]).astype(float),
        _ok_time=d["barn_time"].where(d["outcome"] == "success"),
    )
    g = d.groupby(keys, dropna=False, sort=True)
    out = pd.DataFrame(
        {
            "runs": g.size(),
            "score": g["barn_score"].mean(),
            "success": g["success"].mean(),
            "collision": g["collision"].mean(),
            "timeout": g["timeout"].mean(),
            "time": g["_ok_time"].mean(),
        }
    )
    return out.reset_index()


def barn_summary(df: pd.DataFrame, by=("tuner",)) -> pd.DataFrame:
    """BARN's table: one row per `by` group, each column of `barn_worlds` averaged over
    its worlds (time: over the worlds with a success), plus the number of worlds and
    of runs."""
    by = [by] if isinstance(by, str) else list(by)
    per = barn_worlds(df, by)
    g = per.groupby(by, dropna=False, sort=True)
    out = pd.DataFrame(
        {
            "worlds": g.size(),
            "runs": g["runs"].sum(),
            "score": g["score"].mean(),
            "success": g["success"].mean(),
            "collision": g["collision"].mean(),
            "timeout": g["timeout"].mean(),
            "time": g["time"].mean(),  # pandas skips the NaN of worlds without a success
        }
    )
    return out.reset_index()


# --- robots, and tuners paired on BARN's runs and worlds ---------------------------------------

# (robot radius [m], sensor field of view [deg]) of the two robots conf/ names.
ROBOTS = {
    (0.177, 60.0): "Turtlebot 2, depth camera 60 deg",
    (0.33, 270.0): "Jackal-size disc, lidar 270 deg",
}
FIXED_KINDS = ("fixed", "static")  # tuners that hold one setting for the whole run

PAIRED_BARN_COLUMNS = (
    "robot", "tuner", "reference", "runs", "sr_tuner", "sr_reference", "diff", "diff_lo",
    "diff_hi", "p_mcnemar", "mdd", "tuner_only", "reference_only", "worlds", "score_tuner",
    "score_reference", "score_diff", "score_lo", "score_hi", "p_wilcoxon",
    "worlds_better", "worlds_worse",
)  # fmt: skip


def robot_label(df: pd.DataFrame) -> pd.Series:
    """Which robot drove each row: a name from ROBOTS, else its radius and field of view."""

    def one(r, f) -> str:
        if pd.isna(r) or pd.isna(f):
            return "unknown robot"
        key = (round(float(r), 3), round(float(f), 1))
        return ROBOTS.get(key, f"radius {float(r):g} m, field of view {float(f):g} deg")

    cols = [df.get(c, pd.Series(np.nan, index=df.index)) for c in ("robot_radius", "sensor_fov")]
    return pd.Series([one(r, f) for r, f in zip(*cols, strict=True)], index=df.index)


def runs_table(df: pd.DataFrame) -> pd.DataFrame:
    """Finished BARN runs with `robot` (`robot_label`) and `success`; one row per
    (robot, tuner, world, seed), the first when loaded twice."""
    d = _barn_runs(df)
    d = d.assign(robot=robot_label(d), success=(d["outcome"] == "success"))
    d["world_index"] = pd.to_numeric(d["world_index"], errors="coerce").fillna(0).astype(int)
    return d.drop_duplicates(["robot", "tuner", "world_index", "seed"])


def best_fixed(runs: pd.DataFrame) -> dict[str, str]:
    """{robot: the tuner of a FIXED_KINDS kind with the highest mean BARN score over its
    runs}: chosen on the test runs themselves (in hindsight), so the comparison
    against it is the hard one for every tuner."""
    out = {}
    for robot, g in runs[runs["tuner_kind"].isin(FIXED_KINDS)].groupby("robot", sort=True):
        score = g.groupby("tuner")["barn_score"].mean()
        out[robot] = str(score.sort_values(ascending=False, kind="stable").index[0])
    return out


def _per_world(x: pd.DataFrame, y: pd.DataFrame) -> dict:
    """Mean score per world of the paired runs, tuner minus reference: the mean over
    worlds with a t interval, the Wilcoxon signed-rank p, and the counts of worlds
    better and worse."""
    from scipy import stats

    wx = x.groupby("world_index")["barn_score"].mean()
    wy = y.groupby("world_index")["barn_score"].mean()
    both = wx.index.intersection(wy.index)
    diff = (wx[both] - wy[both]).to_numpy(float)
    n = len(diff)
    mean = float(diff.mean()) if n else math.nan
    if n > 1 and diff.std(ddof=1) > 0:
        half = float(stats.t.ppf(0.975, n - 1) * diff.std(ddof=1) / math.sqrt(n))
    else:
        half = 0.0 if n > 1 else math.nan
    nonzero = diff[np.abs(diff) > 1e-12]
    p = float(stats.wilcoxon(nonzero).pvalue) if len(nonzero) else 1.0
    return {
        "worlds": n,
        "score_tuner": float(wx[both].mean()) if n else math.nan,
        "score_reference": float(wy[both].mean()) if n else math.nan,
        "score_diff": mean,
        "score_lo": mean - half,
        "score_hi": mean + half,
        "p_wilcoxon": p,
        "worlds_better": int((diff > 1e-12).sum()),
        "worlds_worse": int((diff < -1e-12).sum()),
    }


def barn_paired(df: pd.DataFrame, reference: str | None = None) -> pd.DataFrame:
    """Every tuner against `reference` (a tuner name; None: each robot's `best_fixed`),
    per robot, on the runs both finished: per run, the success difference (exact
    McNemar p, paired interval, detectable difference, in the units of `paired.compare`);
    per world, the mean BARN score difference over the worlds (t interval, Wilcoxon)."""
    from analysis import paired

    runs = runs_table(df)
    if runs.empty:
        raise ValueError("no finished BARN runs (world=barn)")
    refs = best_fixed(runs) if reference is None else None
    rows = []
    for robot, g in runs.groupby("robot", sort=True):
        ref_name = reference if reference is not None else refs.get(robot)
        if ref_name is None or ref_name not in set(g["tuner"]):
            continue
        ref = g[g["tuner"] == ref_name].set_index(["world_index", "seed"])
        for tuner, t in g[g["tuner"] != ref_name].groupby("tuner", sort=False):
            t = t.set_index(["world_index", "seed"])
            both = t.index.intersection(ref.index)
            if both.empty:
                continue
            c = paired.compare(t.loc[both, "success"], ref.loc[both, "success"])
            rows.append({
                "robot": robot, "tuner": tuner, "reference": ref_name, "runs": c["n_pairs"],
                "sr_tuner": c["sr_tuner"], "sr_reference": c["sr_dv"], "diff": c["diff"],
                "diff_lo": c["diff_lo"], "diff_hi": c["diff_hi"], "p_mcnemar": c["p_mcnemar"],
                "mdd": c["mdd"], "tuner_only": c["tuner_only"], "reference_only": c["dv_only"],
                **_per_world(t.loc[both].reset_index(), ref.loc[both].reset_index()),
            })  # fmt: skip
    if not rows:
        raise ValueError(f"no tuner shares BARN runs with {reference or 'a fixed setting'}")
    out = pd.DataFrame(rows, columns=list(PAIRED_BARN_COLUMNS))
    return out.sort_values(
        ["robot", "score_diff"], ascending=[True, False], kind="stable"
    ).reset_index(drop=True)


def score_vs_difficulty(df: pd.DataFrame, tuners) -> pd.DataFrame:
    """Per (robot, tuner in `tuners`, world): its mean score and success, and the world's
    difficulty metrics (the first run's record; they depend on the world alone)."""
    from analysis.loading import DIFFICULTY_COLUMNS

    runs = runs_table(df)
    runs = runs[runs["tuner"].isin(list(tuners))]
    cols = [c for c in DIFFICULTY_COLUMNS if c in runs]
    g = runs.groupby(["robot", "tuner", "world_index"], sort=True)
    out = g.agg(score=("barn_score", "mean"), success=("success", "mean"))
    out = out.join(g[cols].first()) if cols else out
    return out.reset_index()


# --- figures -------------------------------------------------------------------------------------

PUBLISHED = {  # the BARN Challenge README's DWA baseline (../docs/barn.md), another robot and simulator
    "robot": "Jackal, Gazebo, ROS move_base (published)",
    "tuner": "DWA baseline (BARN Challenge README)",
    "worlds": 50, "runs": 500, "score": 0.1693, "success": 0.88, "collision": 0.048,
    "timeout": 0.072, "time": 33.5,
}  # fmt: skip


def summary_with_published(df: pd.DataFrame) -> pd.DataFrame:
    """`barn_summary` per (robot, tuner), best score first per robot, then the published
    reference row."""
    d = _barn_runs(df)
    d = d.assign(robot=robot_label(d))
    t = barn_summary(d, by=("robot", "tuner"))
    t = t.sort_values(["robot", "score"], ascending=[True, False], kind="stable")
    return pd.concat([t, pd.DataFrame([PUBLISHED])], ignore_index=True)


def _paths(run_dirs, keys) -> dict[str, tuple[dict, np.ndarray]]:
    """{key: (spec dict, driven path (n, 2))} of the ledger records `keys`."""
    import json
    import sqlite3

    from analysis.loading import find_ledgers

    keys = list(dict.fromkeys(keys))
    out: dict = {}
    for root in run_dirs:
        for path in find_ledgers(root):
            if path.suffix != ".sqlite" or len(out) == len(keys):
                continue
            db = sqlite3.connect(f"file:{path}?mode=ro", uri=True, timeout=60.0)
            try:
                marks = ",".join("?" * len(keys))
                rows = db.execute(
                    f"SELECT key, spec, json_extract(result, '$.path') FROM episodes WHERE key IN ({marks})",
                    keys,
                ).fetchall()
            finally:
                db.close()
            for key, spec, trace in rows:
                xy = np.asarray(json.loads(trace) if trace else [], dtype=float).reshape(-1, 3)[
                    :, 1:
                ]
                out[key] = (json.loads(spec), xy)
    return out


def paths_figure(df: pd.DataFrame, run_dirs, tuners, n_worlds: int = 3):
    """Per robot (rows), `n_worlds` test worlds (columns: the lowest, middle and highest
    mean score of the first of `tuners`) with the driven paths of `tuners` on the
    world's first seed. None when the ledgers hold no paths."""
    import matplotlib.pyplot as plt

    from analysis import style
    from navtuner_cli.experiment.episode import episode_world
    from navtuner_cli.spec import EpisodeSpec
    from navtuner_cli.worlds.draw import draw_world

    runs = runs_table(df)
    runs = runs[runs["tuner"].isin(list(tuners))]
    robots = sorted(runs["robot"].unique())
    if not robots:
        return None
    fig, axes = plt.subplots(
        len(robots), n_worlds, figsize=(3.4 * n_worlds, 4.2 * len(robots)), squeeze=False
    )
    drawn = False
    for row, robot in zip(axes, robots, strict=True):
        g = runs[runs["robot"] == robot]
        first = (
            g[g["tuner"] == tuners[0]]
            .groupby("world_index")["barn_score"]
            .mean()
            .sort_values(kind="stable")
        )
        if first.empty:
            continue
        pick = [
            first.index[int(round(i * (len(first) - 1) / max(n_worlds - 1, 1)))]
            for i in range(n_worlds)
        ]
        for ax, world_index in zip(row, pick, strict=True):
            w = g[g["world_index"] == world_index]
            seed = int(w["seed"].min())
            chosen = w[w["seed"] == seed]
            paths = _paths(run_dirs, chosen["key"])
            if not paths:
                ax.set_axis_off()
                continue
            spec, _ = next(iter(paths.values()))
            world = episode_world(EpisodeSpec.from_dict(spec)).world
            draw_world(world, ax)
            for _, r in chosen.iterrows():
                if r["key"] not in paths or not len(paths[r["key"]][1]):
                    continue
                xy = paths[r["key"]][1]
                ax.plot(xy[:, 0], xy[:, 1], lw=1.6, color=style.tuner_color(r["tuner"]),
                        label=f"{r['tuner']}: {r['outcome']}, score {r['barn_score']:.3f}")  # fmt: skip
                drawn = True
            ax.set_title(f"{robot}\nworld {world_index}, seed {seed}", fontsize=8)
            if ax.get_legend() is not None:
                ax.get_legend().remove()
            ax.legend(fontsize=6, loc="upper center", bbox_to_anchor=(0.5, -0.14))
            ax.set_xlim(-5.0, 0.5)
            ax.set_ylim(1.5, 14.0)
    if not drawn:
        plt.close(fig)
        return None
    fig.tight_layout()
    return fig


def difficulty_figure(table: pd.DataFrame):
    """Per-world mean BARN score (rows: robots) against each difficulty metric (columns),
    one colour per tuner of `score_vs_difficulty`'s table."""
    import matplotlib.pyplot as plt

    from analysis import style
    from analysis.loading import DIFFICULTY_COLUMNS

    cols = [c for c in DIFFICULTY_COLUMNS if c in table and table[c].notna().any()]
    if table.empty or not cols:
        raise ValueError("no difficulty metrics recorded for the BARN runs")
    robots = sorted(table["robot"].unique())
    fig, axes = plt.subplots(
        len(robots), len(cols), figsize=(3.0 * len(cols), 2.8 * len(robots)), squeeze=False
    )
    for row, robot in zip(axes, robots, strict=True):
        g = table[table["robot"] == robot]
        for ax, col in zip(row, cols, strict=True):
            for i, (tuner, t) in enumerate(g.groupby("tuner", sort=False)):
                ax.scatter(t[col], t["score"], s=12, alpha=0.75, marker="os^Dv"[i % 5],
                           color=style.tuner_color(tuner), label=style.tuner_label(tuner))  # fmt: skip
            ax.set_xlabel(col.replace("difficulty.", "").replace("_", " "), fontsize=8)
            ax.set_ylabel("BARN score (world mean)", fontsize=8)
            ax.set_title(robot, fontsize=8)
            ax.tick_params(labelsize=7)
        row[0].legend(fontsize=6)
    fig.tight_layout()
    return fig
