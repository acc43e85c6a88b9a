"""Choosing a library of complementary fixed settings from runs on shared problems.

Candidates are the fixed configurations of the runs (named presets keep their
name; the package's `fixed` preset is named by its parameters, "DV" at the
defaults: `paired.fixed_rows`), each run on the same problems (cell and seed).
Only the problems every candidate finished count, pooled over the cells, at the
runs' most common start perturbation (a re-run at a tiny perturbation is the
noise floor's, not a candidate's).

The rule, greedy complementarity:
1. member 0 is the candidate with the highest pooled success rate (the best
   single setting; a chooser starts from it and has to beat it);
2. each next member is the candidate that solves the most problems no member
   solves yet (ties: the higher success rate, then the name);
3. stop at `k` members, or when the best next candidate adds fewer than
   `min_gain` of the problems (a share: gains at the noise floor, about 1 % of
   outcomes flipping under a 0.1 mm start perturbation, are chance).

The coverage after m members is the hindsight best-of-m: what a chooser that
always picked a successful member would reach, an upper bound.
"""

from __future__ import annotations

import numpy as np
import pandas as pd

from analysis import paired
from navtuner_cli import params as P
from navtuner_cli.stats import auc, auc_se

RULE = (
    "greedy complementarity: member 0 has the highest pooled success rate; each next "
    "member solves the most problems no earlier member solves (ties: higher success rate, "
    "then name); stop at k members or when the best adds less than min_gain of the problems"
)


def success_matrix(df: pd.DataFrame) -> tuple[pd.DataFrame, dict[str, dict]]:
    """(S, params): S has one row per problem (scene, level, seed) every candidate
    finished and one bool column per candidate; params maps each candidate to its
    seven values."""
    d = paired.fixed_rows(df)
    reference = d["jitter"].value_counts().index[0]
    d = d[d["jitter"] == reference]
    d = d.drop_duplicates([*paired.KEY, "config"])
    s = d.pivot_table(
        index=["scene", "level", "world_index", "seed"],
        columns="config",
        values="success",
        aggfunc="first",
    ).dropna()
    if s.empty:
        raise ValueError("the candidates share no problem (run them on the same seeds and cells)")
    first = d.drop_duplicates("config").set_index("config")
    params = {c: {n: _plain(first.loc[c, f"param.{n}"], n) for n in P.NAMES} for c in s.columns}
    return s.astype(bool), params


def _plain(value, name: str):
    return int(value) if name == "feasibility_check_no_poses" else float(value)


def choose(s: pd.DataFrame, k: int, min_gain: float = 0.01) -> list[dict]:
    """The members `RULE` picks from the success matrix `s` (problems x candidates):
    name, adds (problems it solves that no earlier member does) and coverage (share
    solved by it or an earlier member), in order."""
    if k < 1:
        raise ValueError("a library needs k >= 1 members")
    x = s.to_numpy(bool)
    names = [str(c) for c in s.columns]
    sr = x.mean(axis=0)
    n = x.shape[0]
    covered = np.zeros(n, dtype=bool)
    members: list[dict] = []
    left = list(range(len(names)))
    while left and len(members) < k:
        adds = {j: int((x[:, j] & ~covered).sum()) for j in left}
        j = min(left, key=lambda j: (-adds[j], -sr[j], names[j]))
        if members and adds[j] < max(1, min_gain * n):
            break
        covered |= x[:, j]
        members.append({"name": names[j], "adds": adds[j], "coverage": float(covered.mean())})
        left.remove(j)
    return members


def build(df: pd.DataFrame, k: int = 4, min_gain: float = 0.01) -> dict:
    """The library (the library.json content less what only the caller knows: runs)
    that `RULE` chooses from the fixed episodes of `df`."""
    s, params = success_matrix(df)
    members = choose(s, k, min_gain)
    levels = s.index.get_level_values("level")
    cells = list(dict.fromkeys(f"{sc}, {lv}" for sc, lv in zip(
        s.index.get_level_values("scene"), levels, strict=True)))  # fmt: skip
    cell_of = np.array([f"{sc}, {lv}" for sc, lv in zip(
        s.index.get_level_values("scene"), levels, strict=True)])  # fmt: skip

    def rates(name: str) -> dict:
        col = s[name].to_numpy(bool)
        return {"sr": float(col.mean()),
                "sr_cells": {c: float(col[cell_of == c].mean()) for c in cells}}  # fmt: skip

    seeds = s.index.get_level_values("seed")
    return {
        "format": "navtuner-library/1",
        "rule": RULE,
        "k": int(k),
        "min_gain": float(min_gain),
        "problems": int(len(s)),
        "cells": cells,
        "seeds": [int(seeds.min()), int(seeds.max())],
        "best_of_k": float(members[-1]["coverage"]),
        "best_of_all": float(s.to_numpy(bool).any(axis=1).mean()),
        "members": [{**m, "params": params[m["name"]], **rates(m["name"])} for m in members],
        "candidates": sorted(
            ({"name": str(c), **rates(str(c))} for c in s.columns), key=lambda r: -r["sr"]
        ),
    }


def table(library: dict) -> pd.DataFrame:
    """One row per member: name, SR pooled and per cell, adds and coverage (fractions)."""
    rows = []
    for i, m in enumerate(library["members"]):
        row = {"member": i, "name": m["name"], "sr": m["sr"]}
        row.update({f"sr {c}": v for c, v in m.get("sr_cells", {}).items()})
        row.update({"adds": m["adds"], "coverage": m["coverage"],
                    "setting": P.params_text(m["params"])})  # fmt: skip
        rows.append(row)
    return pd.DataFrame(rows)


def choices(df: pd.DataFrame) -> pd.DataFrame:
    """Per chooser tuner, scene and level: its episodes (n), the share of them that held
    each library member (a column per member, fractions) and the success rate of the
    episodes that held it (`sr <member>`)."""
    d = df[df["member"].notna()] if "member" in df else df.iloc[0:0]
    if d.empty:
        raise ValueError("no episode of a chooser tuner (none records the member it held)")
    d = paired.problem_rows(d)
    from analysis import metrics

    d = metrics.add_scene(d)
    rows = []
    for (tuner, scene, level), g in d.groupby(["tuner", "scene", "level"], sort=False):
        row = {"tuner": tuner, "scene": scene, "level": level, "n": int(len(g))}
        for member, h in g.groupby("member", sort=True):
            row[str(member)] = len(h) / len(g)
            row[f"sr {member}"] = float(h["success"].mean())
        rows.append(row)
    return pd.DataFrame(rows)


def _decision_counts(text) -> dict[str, int]:
    """'name:count;name:count' (the member_decisions column) as {name: count}."""
    out = {}
    for part in str(text).split(";"):
        name, _, count = part.rpartition(":")
        out[name] = int(count)
    return out


def decisions(df: pd.DataFrame) -> pd.DataFrame:
    """Per tuner that re-decides among library members (a DQN over members: the
    `member_decisions` column), scene and level: episodes (n), the share of all its
    decisions that held each member (a column per member, fractions, library order),
    the share of episodes that left member 0 at least once (`switched`), and the
    success rate of those episodes and of the ones that held member 0 throughout."""
    d = df[df["member_decisions"].notna()] if "member_decisions" in df else df.iloc[0:0]
    if d.empty:
        raise ValueError("no episode of a tuner that re-decides among library members")
    from analysis import metrics

    d = metrics.add_scene(paired.problem_rows(d))
    rows = []
    for (tuner, scene, level), g in d.groupby(["tuner", "scene", "level"], sort=False):
        counts = [_decision_counts(t) for t in g["member_decisions"]]
        names = list(dict.fromkeys(n for c in counts for n in c))
        total = {n: sum(c.get(n, 0) for c in counts) for n in names}
        every = max(sum(total.values()), 1)
        first = names[0]
        moved = np.array([sum(v for k, v in c.items() if k != first) > 0 for c in counts])
        ok = g["success"].to_numpy(bool)
        row = {"tuner": tuner, "scene": scene, "level": level, "n": int(len(g))}
        row.update({n: total[n] / every for n in names})
        row.update({"switched": float(moved.mean()),
                    "sr switched": float(ok[moved].mean()) if moved.any() else np.nan,
                    f"sr held {first}": float(ok[~moved].mean()) if (~moved).any() else np.nan})  # fmt: skip
        rows.append(row)
    return pd.DataFrame(rows)


# ------------------------------------------------------------------ predictability

# What a problem's own measurements say of it: the difficulty metrics of its world and
# obstacles (BARN's five) and its reference path length. They describe the whole
# problem, more than a robot senses at its start: if they cannot tell which member
# solves a problem, a chooser reading the first observation has little hope.
FEATURES = (*(f"difficulty.{n}" for n in ("distance_closest_obstacle", "average_visibility",
            "dispersion", "characteristic_dimension", "tortuosity")), "l_min")  # fmt: skip


def cross_validated_scores(x: np.ndarray, y: np.ndarray, folds: int = 5, seed: int = 0,
                           l2: float = 1.0) -> np.ndarray:  # fmt: skip
    """Out-of-fold scores of an L2-penalised logistic regression of `y` on `x`
    (features standardised on each training fold; fold of a row fixed by `seed`)."""
    from scipy import optimize

    x, y = np.asarray(x, float), np.asarray(y, float)
    n = len(y)
    order = np.random.default_rng(seed).permutation(n)
    out = np.zeros(n)
    for f in range(min(int(folds), n)):
        test = order[f :: int(folds)]
        train = np.setdiff1d(order, test)
        mu, sd = x[train].mean(axis=0), x[train].std(axis=0) + 1e-9
        a = np.c_[np.ones(len(train)), (x[train] - mu) / sd]
        b = np.c_[np.ones(len(test)), (x[test] - mu) / sd]
        yt = y[train]

        def loss(w, a=a, yt=yt):
            z = a @ w
            p = 1.0 / (1.0 + np.exp(-z))
            grad = a.T @ (p - yt) + 2 * l2 * np.r_[0.0, w[1:]]
            return float(np.sum(np.logaddexp(0.0, z) - yt * z) + l2 * np.sum(w[1:] ** 2)), grad

        w = optimize.minimize(loss, np.zeros(a.shape[1]), jac=True, method="L-BFGS-B").x
        out[test] = b @ w
    return out


def predictability(df: pd.DataFrame, folds: int = 5, seed: int = 0) -> pd.DataFrame:
    """How well the problems' own measurements (`FEATURES`, plus the placement) predict
    the outcomes of fixed settings run on shared problems (`success_matrix`, pooled).

    First row: the best single setting's success (does difficulty predict failure?);
    then one row per other setting j: on the problems where exactly one of the best and
    j succeeds (discordant: where choosing matters), whether j is the one. Each with the
    out-of-fold AUC of a logistic regression (`cross_validated_scores`) and its
    Hanley-McNeil standard error; 0.5 is no information."""
    s, _ = success_matrix(df)
    d = paired.fixed_rows(df).drop_duplicates(["scene", "level", "world_index", "seed"])
    d = d.set_index(["scene", "level", "world_index", "seed"])
    cols = [c for c in FEATURES if c in d and d[c].notna().any()]
    if not cols:
        raise ValueError("the episodes carry no difficulty metrics to predict from")
    x = d.loc[s.index, cols].astype(float)
    x["nonuniform"] = (d.loc[s.index, "placement"] == "nonuniform").astype(float)
    x = x.fillna(x.mean()).to_numpy()
    best = str(s.mean().idxmax())
    rows = []

    def row(setting, question, mask, positive):
        n1, n0 = int(positive.sum()), int((~positive).sum())
        a = auc(cross_validated_scores(x[mask], positive, folds, seed), positive) if n1 and n0 and len(positive) >= 2 * folds else float("nan")  # fmt: skip
        rows.append({"setting": setting, "question": question, "n": int(mask.sum()),
                     "positives": n1, "auc": a, "auc_se": auc_se(a, n1, n0)})  # fmt: skip

    everything = np.ones(len(s), bool)
    row(best, "succeeds (all problems)", everything, s[best].to_numpy(bool))
    for j in s.columns:
        if str(j) == best:
            continue
        disc = s[best].to_numpy(bool) != s[j].to_numpy(bool)
        row(str(j), f"succeeds where exactly one of it and {best} does", disc,
            s[j].to_numpy(bool)[disc])  # fmt: skip
    out = pd.DataFrame(rows)
    out.attrs["features"] = [*cols, "nonuniform"]
    return out
