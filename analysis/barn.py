"""BARN's results table (docs/barn.md) from an episode DataFrame (`analysis.load`).

As the BARN Challenge reports a test: per world, over its runs, the mean score,
the success, collision and timeout rates and the mean time (AT, the run's clock)
of the successful runs; then each of those averaged over the worlds (the time over
the worlds with at least one success). Only finished BARN episodes count (those
with a score); a run ended as `stuck` (episode.no_progress_timeout, off for BARN by
default) counts as a timeout, the other way of not arriving in time.
"""

from __future__ import annotations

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
