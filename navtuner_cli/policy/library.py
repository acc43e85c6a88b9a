"""The library.json format: a family of strong fixed settings a chooser picks among.

`navtuner library build` writes it (navtuner_cli.pipelines.library, chosen by
analysis.library); the chooser tuners read it (navtuner_cli.tuners.chooser; a
trained chooser keeps a copy inside its checkpoint, so a model always runs with
the members it was trained on). Member 0 is the best single setting of the
problems the library was built on: what a chooser applies before it decides and
the setting it has to beat.

    {"format": "navtuner-library/1",
     "rule": "greedy complementarity ...", "k": 4, "min_gain": 1,
     "problems": 600, "cells": ["rho 0.75, 100 %", "non-uniform, 100 %"],
     "seeds": [30000, 30299], "runs": [...], "best_of_k": 0.93,
     "members": [{"name": "family_mode_b", "params": {7 values},
                  "sr": 0.87, "sr_cells": {cell: sr}, "adds": 522, "coverage": 0.87}, ...],
     "candidates": [{"name", "sr", "sr_cells"}, ...]}

`adds` is the number of problems a member solves that no earlier member does
(for member 0: all it solves); `coverage` the share of problems solved by it or
an earlier member (the hindsight best-of-k so far).
"""

from __future__ import annotations

from pathlib import Path

from navtuner_cli import params as P
from navtuner_cli.errors import NavTunerError
from navtuner_cli.params import Params
from navtuner_cli.policy import jsonfile

FORMAT = "navtuner-library/1"
FILENAME = "library.json"


def validate(table, source: str = FILENAME) -> dict:
    """`table` checked field by field; NavTunerError naming the first bad one."""

    def bad(why: str):
        raise NavTunerError(f"{source} is not a valid {FILENAME}: {why}")

    if not isinstance(table, dict) or table.get("format") != FORMAT:
        bad(f"format is not {FORMAT!r}")
    members = table.get("members")
    if not isinstance(members, list) or not members:
        bad("no members")
    names = set()
    for i, m in enumerate(members):
        if not isinstance(m, dict):
            bad(f"member {i} is not an object")
        for k in ("name", "params", "sr", "adds", "coverage"):
            if k not in m:
                bad(f"member {i} has no {k!r}")
        if m["name"] in names:
            bad(f"member {i}: the name {m['name']!r} is used twice")
        names.add(m["name"])
        params = m["params"]
        if not isinstance(params, dict) or set(params) != set(P.NAMES):
            bad(f"member {i}: params must give all of {list(P.NAMES)}")
        try:
            P.from_mapping(params)
        except NavTunerError as exc:
            bad(f"member {i}: {exc}")
    return table


def read(path: Path | str) -> dict:
    return jsonfile.read(path, FILENAME, validate)


def write(path: Path | str, table: dict) -> Path:
    return jsonfile.write(path, table, validate)


def member_params(table: dict) -> list[Params]:
    """Each member's seven values, in library order."""
    return [P.from_mapping(m["params"]) for m in table["members"]]


def member_names(table: dict) -> list[str]:
    return [m["name"] for m in table["members"]]
