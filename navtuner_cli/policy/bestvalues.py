"""best_values.json, the file: its format, validation, reading and writing.

    {"version": 1, "rhos": [...], "parameters": {name: {"best": [value per rho],
     "candidates": [{"rho", "value", "sr", "path_length", "time", "n"}, ...]}}}

A mean over no successes is written as null (JSON has no NaN). The oracle
tuner and the warm-start training read it; `analysis.value_selection` selects the
values from sweep episodes and writes it.
"""

from __future__ import annotations

import math
from pathlib import Path

from navtuner_cli import params as P
from navtuner_cli.errors import NavTunerError
from navtuner_cli.policy import jsonfile
from navtuner_cli.runfolder import BEST_VALUES_FILE as FILENAME  # noqa: F401 - re-exported

VERSION = 1
CANDIDATE_KEYS = ("rho", "value", "sr", "path_length", "time", "n")


def validate(table, source: str = "best values") -> dict:
    """Check the structure of a best-values table; NavTunerError naming the first problem."""

    def bad(why: str):
        raise NavTunerError(f"invalid {source}: {why}")

    def number(x) -> bool:
        return isinstance(x, int | float) and not isinstance(x, bool) and math.isfinite(x)

    if not isinstance(table, dict):
        bad("not a JSON object")
    if table.get("version") != VERSION:
        bad(f"version {table.get('version')!r}, expected {VERSION}")
    rhos = table.get("rhos")
    if not isinstance(rhos, list) or not rhos or not all(number(r) for r in rhos):
        bad("'rhos' must be a non-empty list of numbers")
    if sorted(rhos) != rhos or len(set(rhos)) != len(rhos):
        bad("'rhos' must be increasing")
    parameters = table.get("parameters")
    if not isinstance(parameters, dict) or not parameters:
        bad("'parameters' must be a non-empty object")
    for name, entry in parameters.items():
        if name not in P.NAMES:
            bad(f"unknown parameter {name!r}")
        if not isinstance(entry, dict):
            bad(f"{name}: entry is not an object")
        best = entry.get("best")
        if not isinstance(best, list) or len(best) != len(rhos) or not all(map(number, best)):
            bad(f"{name}: 'best' must list one number per rho ({len(rhos)})")
        lo, hi = min(P.BINS[name]), max(P.BINS[name])
        if not all(lo - 1e-9 <= b <= hi + 1e-9 for b in best):
            bad(f"{name}: best value outside [{lo}, {hi}]")
        cands = entry.get("candidates", [])
        if not isinstance(cands, list):
            bad(f"{name}: 'candidates' must be a list")
        for c in cands:
            if not isinstance(c, dict) or any(k not in c for k in CANDIDATE_KEYS):
                bad(f"{name}: a candidate lacks one of {list(CANDIDATE_KEYS)}")
            if not all(number(c[k]) for k in ("rho", "value", "sr", "n")):
                bad(f"{name}: candidate rho/value/sr/n must be numbers")
            if not all(c[k] is None or number(c[k]) for k in ("path_length", "time")):
                bad(f"{name}: candidate path_length/time must be numbers or null")
    return table


def write(path: Path | str, table: dict) -> Path:
    """Validate and write `table` (from `build`) as JSON; returns the path written."""
    return jsonfile.write(path, table, validate)


def read(path: Path | str) -> dict:
    return jsonfile.read(path, "best-values file", validate)
