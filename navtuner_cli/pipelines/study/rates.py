"""Rates and projections: seconds per unit of work, measured by this study's
finished units or taken from conf/reproduce/rates.yaml, and the wall time a plan
would take on 1..N workers (`--plan`).
"""

from __future__ import annotations

import json
import math
import os
from collections.abc import Sequence
from pathlib import Path

from navtuner_cli.errors import NavTunerError
from navtuner_cli.pipelines.study.units import RATES_FILE, STAGES, WORKERS, Study, load_yaml
from navtuner_cli.runfolder import STUDY_STATE_FILE as STATE_FILE


def _measured_rates(runs: Path) -> dict[str, dict]:
    """Seconds per unit of each rate key, from every study's reproduce.json under
    `runs`: the measurement over the largest amount wins."""
    best: dict[str, dict] = {}
    for path in sorted(Path(runs).glob(f"*/{STATE_FILE}")):
        try:
            state = json.loads(path.read_text())
        except (OSError, ValueError):
            continue
        for rec in (state.get("units") or {}).values():
            for m in rec.get("measured", []):
                key, amount = m.get("key"), float(m.get("amount", 0))
                cpu = float(m.get("cpu_s") or 0)
                if not key or amount <= 0 or cpu <= 0:
                    continue
                if key not in best or amount > best[key]["amount"]:
                    best[key] = {"rate": cpu / amount, "amount": amount, "source": str(path)}
    return best


def rates(runs: Path) -> dict[str, dict]:
    """Measured rates, completed by the reference rates of conf/reproduce/rates.yaml."""
    from navtuner_cli.paths import conf_dir

    ref = load_yaml(conf_dir() / "reproduce" / RATES_FILE)
    table = {
        str(k): {"rate": float(v), "amount": 0.0, "source": "reference"}
        for k, v in (ref.get("rates") or {}).items()
    }
    table.update(_measured_rates(runs))
    return table


def rate_of(key: str, table: dict[str, dict]) -> tuple[float, str]:
    """The rate of `key`, or of the same stage at the nearest time limit, scaled by it."""
    if key in table:
        return table[key]["rate"], table[key]["source"]
    stem, _, limit = key.partition("@")
    same = [k for k in table if k.partition("@")[0] == stem and k.partition("@")[2]]
    if limit and same:
        want = float(limit)
        k = min(same, key=lambda k: abs(math.log(float(k.partition("@")[2]) / want)))
        return table[k]["rate"] * want / float(
            k.partition("@")[2]
        ), f"{table[k]['source']} (scaled from {k})"
    raise NavTunerError(f"no measured or reference rate for {key} in conf/reproduce/{RATES_FILE}")


def projection(study: Study, workers: Sequence[int] = WORKERS, runs: Path | None = None) -> dict:
    """The plan as one JSON-able object: per stage its episodes, rollouts and
    projected seconds at this machine's rates, and the total on N dask workers."""
    from navtuner_cli.config import compose, runs_dir

    runs = Path(runs) if runs is not None else runs_dir(compose(study.overrides))
    table = rates(runs)
    local = local_jobs(study) or 1
    stages = []
    total, serial = 0.0, 0.0
    parallel_cpu = 0.0  # seconds of one worker, over the episode stages
    used: dict[str, tuple[float, str]] = {}  # rate key -> (seconds per unit, source)
    for stage in STAGES:
        units = [u for u in study.units if u.stage == stage]
        if not units:  # a selection (--only) without this stage
            continue
        s = 0.0
        for u in units:
            for c in u.costs:
                r, src = rate_of(c.key, table)
                used[c.key] = (r, src)
                s += r * c.amount / (local if c.parallel else 1)
                if c.parallel:
                    parallel_cpu += r * c.amount
                else:
                    serial += r * c.amount
        stages.append({
            "name": stage, "units": len(units), "episodes": sum(u.episodes for u in units),
            "rollouts": sum(u.rollouts for u in units), "projected_s": round(s, 1),
        })  # fmt: skip
        total += s
    return {
        "scale": study.scale,
        "out": str(study.out),
        "stages": stages,
        "evaluation": {k: study.evaluation[k] for k in ("scenes", "levels", "tuners", "seeds")},
        "projected_s": round(total, 1),
        "local_workers": local,
        "projected_s_per_workers": {str(n): round(serial + parallel_cpu / n, 1) for n in workers},
        "rates": {
            k: {"s_per_unit": round(r, 4), "source": src} for k, (r, src) in sorted(used.items())
        },
    }


def local_jobs(study: Study) -> int | None:
    """The local executor's worker processes (n_jobs 0: all cores); None on a dask cluster,
    whose size this process does not know."""
    from navtuner_cli.config import compose

    return local_workers(compose(study.overrides))


def local_workers(cfg) -> int | None:
    """`local_jobs` of a composed config."""
    if cfg.executor.kind != "local":
        return None
    return int(cfg.executor.n_jobs) or (os.cpu_count() or 1)
