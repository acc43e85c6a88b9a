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
