"""best_values.json: the best value of each swept parameter per obstacle spacing rho.

The selection (REFERENCE section 5) is `analysis.metrics.rank_values`: highest
SR, ties by mean path length, then mean time, over the single-parameter sweep
of that parameter. The file keeps every candidate so the choice can be audited;
its format, reading and writing live in `navtuner_cli.policy.bestvalues`, below
the tuners and the training code that read it.
"""

from __future__ import annotations

import math

import pandas as pd

from analysis import metrics
from navtuner_cli.errors import NavTunerError
from navtuner_cli.policy.bestvalues import (  # noqa: F401 - the file format, re-exported
    CANDIDATE_KEYS,
    FILENAME,
    VERSION,
    read,
    validate,
    write,
)

_CANDIDATE_KEYS = CANDIDATE_KEYS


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
