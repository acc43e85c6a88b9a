"""The static search in the report: optimisation history and parameter importances.

Reads what `navtuner tune-static` writes next to its studies: static_best.json
(the chosen setting and PED-ANOVA importances per study) and static_trials.csv
(every trial's objective). One row of panels per study: the success rate of
each trial with the best so far, and the importance of each parameter.
"""

from __future__ import annotations

import numpy as np
import pandas as pd

from analysis import style
from navtuner_cli import params as P
from navtuner_cli.runfolder import TRIALS_FILE  # noqa: F401 - re-exported


def best_table(table: dict) -> pd.DataFrame:
    """One row per study: condition, chosen values, objective and search size."""
    rows = []
    for e in table["entries"]:
        dv = e.get("dv_objective") or {}
        rows.append(
            {
                "study": e["study"],
                "world": e["world"],
                "placement": e["placement"]
                + (f" rho {e['rho']:g}" if e["placement"] == "uniform" else ""),
                "levels (%)": ", ".join(f"{100 * f:g}" for f in e["fractions"]),
                "space": e["space"],
                **{P.SYMBOLS[k]: v for k, v in e["params"].items()},
                "SR (%)": 100 * e["objective"]["sr"],
                "SPL": e["objective"]["spl"],
                "DV SR (%)": 100 * dv["sr"] if dv else np.nan,
                "episodes": e["objective"]["episodes"],
                "trials": e["trials"],
                "search (s)": e.get("wall_time_s", np.nan),
            }
        )
    return pd.DataFrame(rows)


def search_figure(table: dict, trials: pd.DataFrame):
    """History (SR per trial, best so far) and importances, one row per study."""
    entries = table["entries"]
    if not entries:
        raise ValueError("no study in static_best.json")
    with style.rc_context():
        fig = style.new_figure(2 * style.PANEL_WIDTH, style.PANEL_HEIGHT * len(entries))
        axes = np.atleast_2d(fig.subplots(len(entries), 2, squeeze=False))
        for (ax_h, ax_i), e in zip(axes, entries, strict=True):
            t = trials[(trials["study"] == e["study"]) & (trials["state"] == "complete")]
            t = t.sort_values("trial")
            x = t["trial"].to_numpy(dtype=float)
            sr = 100 * t["sr"].to_numpy(dtype=float)
            best = 100 * _best_so_far(t)
            ax_h.plot(x, sr, "o", color="#4292c6", alpha=0.7, label="trial")
            ax_h.step(x, best, where="post", color="#d62728", label="best so far")
            dv = t[t["dv"].astype(bool)] if "dv" in t else t.iloc[:0]
            if len(dv):
                ax_h.axhline(
                    100 * float(dv["sr"].iloc[0]), color="#222222", ls="--", lw=0.8, label="DV"
                )
            ax_h.set_xlabel("trial")
            ax_h.set_ylabel("SR on training seeds (%)")
            ax_h.set_title(
                f"{e['study']}: {e['space'].upper()}, {e['objective']['episodes']} episodes/trial"
            )
            ax_h.legend(loc="lower right")
            imp = e.get("importances") or {}
            names = list(e["params"])
            vals = [float(imp.get(n, 0.0)) for n in names]
            ax_i.barh([P.SYMBOLS[n] for n in names], vals, color="#41ab5d")
            ax_i.invert_yaxis()
            ax_i.set_xlim(0, 1)
            ax_i.set_xlabel("PED-ANOVA importance")
            chosen = ", ".join(f"{P.SYMBOLS[k]} {v:g}" for k, v in e["params"].items())
            ax_i.set_title(f"best: {chosen}" if len(chosen) < 60 else "importances")
            if not imp:
                ax_i.text(0.5, 0.5, "too few trials", transform=ax_i.transAxes, ha="center")
    return fig


def _best_so_far(t: pd.DataFrame) -> np.ndarray:
    """SR of the best trial so far by objective (SR, SPL breaking ties)."""
    obj = t["objective"].to_numpy(dtype=float)
    sr = t["sr"].to_numpy(dtype=float)
    out = np.empty_like(sr)
    best = -np.inf
    cur = np.nan
    for i, (o, s) in enumerate(zip(obj, sr, strict=True)):
        if o > best:
            best, cur = o, s
        out[i] = cur
    return out


# --- held-out comparison -----------------------------------------------------------------------

# What makes two episodes of different tuners the same trial: scene, condition and seed.
PAIR_KEYS = ("world", "layout", "placement", "rho", "fraction", "seed")


def _condition(world, placement, rho, fraction) -> str:
    where = f"{placement} rho {rho:g}" if placement == "uniform" else str(placement)
    return f"{world}, {where}, {100 * fraction:g} %"


def paired(df: pd.DataFrame, baseline: str = "fixed") -> pd.DataFrame:
    """Each tuner against `baseline` on the episodes both ran (same scene and seed).

    Per condition and tuner: pairs, both SRs, the paired difference with its
    95 % interval, the discordant counts (b: only the baseline succeeded, c: only
    the tuner) and the exact McNemar p, all from `analysis.paired.compare`.
    """
    from analysis.metrics import defaults_mask
    from analysis.paired import compare

    d = df[df["status"] == "done"].copy()
    # A fixed tuner set off the defaults is a parameter sweep, not DV: pairing it
    # under the same name would mix its outcomes into DV's.
    if "tuner_kind" in d:  # loaded ledgers always have it (and the param.* columns)
        d = d[(d["tuner_kind"] != "fixed") | defaults_mask(d)]
    d["uniform_rho"] = np.where(d["placement"] == "uniform", d["rho"], np.nan)
    d["ok"] = d["outcome"] == "success"
    keys = [k if k != "rho" else "uniform_rho" for k in PAIR_KEYS]
    wide = d.pivot_table(index=keys, columns="tuner", values="ok", aggfunc="first", dropna=False)
    if baseline not in wide:
        raise ValueError(f"no {baseline} episodes to pair with")
    rows = []
    cond_keys = ["world", "placement", "uniform_rho", "fraction"]
    for cond, block in wide.groupby(level=cond_keys, dropna=False):
        for tuner in [t for t in style.tuner_order(block.columns) if t != baseline]:
            pair = block[[baseline, tuner]].dropna()
            n = len(pair)
            if n == 0:
                continue
            st = compare(pair[tuner].astype(bool), pair[baseline].astype(bool))
            world, placement, rho, fraction = cond
            rows.append(
                {
                    "condition": _condition(world, placement, rho, fraction),
                    "tuner": tuner,
                    "pairs": n,
                    "SR (%)": 100 * st["sr_tuner"],
                    f"SR {baseline} (%)": 100 * st["sr_dv"],
                    "diff (points)": 100 * st["diff"],
                    "95 % CI low": 100 * st["diff_lo"],
                    "95 % CI high": 100 * st["diff_hi"],
                    "only tuner": st["tuner_only"],  # the order of every paired table
                    "only baseline": st["dv_only"],
                    "p McNemar": st["p_mcnemar"],
                    "detectable (points)": 100 * st["mdd"],
                }
            )
    if not rows:
        raise ValueError(f"no tuner shares seeds with {baseline}")
    return pd.DataFrame(rows)
