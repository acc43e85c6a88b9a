"""best_values.json: the best value of each swept parameter per obstacle spacing rho.

The selection (REFERENCE section 5) is `analysis.metrics.rank_values`: highest
SR, ties by mean path length, then mean time, over the single-parameter sweep
of that parameter. The file keeps every candidate so the choice can be audited:

    {"version": 1, "rhos": [...], "parameters": {name: {"best": [value per rho],
     "candidates": [{"rho", "value", "sr", "path_length", "time", "n"}, ...]}}}

A mean over no successes is written as null (JSON has no NaN).
"""

from __future__ import annotations

import json
import math
from pathlib import Path

import pandas as pd

from analysis import metrics
from navtuner_cli import params as P
from navtuner_cli.errors import NavTunerError

VERSION = 1
FILENAME = "best_values.json"
_CANDIDATE_KEYS = ("rho", "value", "sr", "path_length", "time", "n")


def select_best(df: pd.DataFrame, param: str) -> pd.DataFrame:
    """Per rho, the best value of `param`: columns rho, value, sr, path_length, time, n."""
    best = metrics.best_value(df, param)
    return best[list(_CANDIDATE_KEYS)].reset_index(drop=True)


def candidates(df: pd.DataFrame, param: str) -> pd.DataFrame:
    """Every (rho, value) of the sweep of `param` with its SR, means and episode count."""
    stats = metrics.value_stats(df, param)
    return stats[list(_CANDIDATE_KEYS)].sort_values(["rho", "value"]).reset_index(drop=True)


def _num(x):
    x = float(x)
    return None if math.isnan(x) else x


def _value(param: str, v):
    return int(round(float(v))) if param == "feasibility_check_no_poses" else float(v)


def build(df: pd.DataFrame, params=None) -> dict:
    """The best-values table of `params` (default: every parameter with sweep data)."""
    params = list(params) if params is not None else metrics.swept_parameters(df)
    if not params:
        raise NavTunerError("no single-parameter sweep in the data: no best values to select")
    table: dict = {"version": VERSION, "rhos": None, "parameters": {}}
    for name in params:
        best = select_best(df, name)
        if best.empty:
            raise NavTunerError(f"no sweep of {name} in the data")
        rhos = [float(r) for r in best["rho"]]
        if table["rhos"] is None:
            table["rhos"] = rhos
        elif rhos != table["rhos"]:
            raise NavTunerError(f"sweep of {name} covers rho {rhos}, others cover {table['rhos']}")
        cands = [
            {
                "rho": float(r.rho),
                "value": _value(name, r.value),
                "sr": float(r.sr),
                "path_length": _num(r.path_length),
                "time": _num(r.time),
                "n": int(r.n),
            }
            for r in candidates(df, name).itertuples()
        ]
        table["parameters"][name] = {
            "best": [_value(name, v) for v in best["value"]],
            "candidates": cands,
        }
    return validate(table)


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
            if not isinstance(c, dict) or any(k not in c for k in _CANDIDATE_KEYS):
                bad(f"{name}: a candidate lacks one of {list(_CANDIDATE_KEYS)}")
            if not all(number(c[k]) for k in ("rho", "value", "sr", "n")):
                bad(f"{name}: candidate rho/value/sr/n must be numbers")
            if not all(c[k] is None or number(c[k]) for k in ("path_length", "time")):
                bad(f"{name}: candidate path_length/time must be numbers or null")
    return table


def write(path: Path | str, table: dict) -> Path:
    """Validate and write `table` (from `build`) as JSON; returns the path written."""
    validate(table)
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_suffix(path.suffix + ".tmp")
    tmp.write_text(json.dumps(table, indent=2) + "\n")
    tmp.replace(path)  # readers never see a half-written file
    return path


def read(path: Path | str) -> dict:
    path = Path(path)
    if not path.is_file():
        raise NavTunerError(f"no best-values file at {path}")
    try:
        table = json.loads(path.read_text())
    except (OSError, UnicodeDecodeError, json.JSONDecodeError) as exc:
        raise NavTunerError(f"unreadable best-values file {path}: {exc}") from None
    return validate(table, source=str(path))


def curve(table: dict, param: str) -> tuple[list[float], list[float]]:
    """(rhos, best values) of `param`; NavTunerError if the table lacks it."""
    try:
        return list(table["rhos"]), list(table["parameters"][param]["best"])
    except KeyError:
        raise NavTunerError(f"best values have no entry for {param}") from None


def candidates_frame(table: dict) -> pd.DataFrame:
    """All candidates of a table as one DataFrame with a `parameter` column."""
    rows = [
        {"parameter": name, **c}
        for name, entry in table["parameters"].items()
        for c in entry.get("candidates", [])
    ]
    df = pd.DataFrame(rows, columns=["parameter", *_CANDIDATE_KEYS])
    return df.astype({"path_length": float, "time": float})
