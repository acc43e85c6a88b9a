"""What a sweep, collection or static search would run, and how long it would take
(`--plan`): its episodes counted by world and time limit, each at the seconds per
episode this machine measured (the studies' reproduce.json under the runs folder)
or the reference rate of conf/reproduce/rates.yaml, spread over the local workers.
"""

from __future__ import annotations

from collections import Counter
from collections.abc import Iterable
from dataclasses import dataclass, field


@dataclass
class Projection:
    episodes: int
    workers: int | None  # local worker processes; None on a dask cluster of unknown size
    worker_s: float  # seconds of one worker for all of it
    rates: dict[str, tuple[int, float, str]] = field(default_factory=dict)  # key -> (n, s/ep, source)

    @property
    def wall_s(self) -> float:
        return self.worker_s / (self.workers or 1)

    def lines(self) -> list[str]:
        if not self.episodes:
            return ["  projected: nothing to run"]
        where = (f"{_hms(self.wall_s)} here ({self.workers} local workers)" if self.workers
                 else f"{_hms(self.worker_s)} of one dask worker (divide by the cluster's size)")  # fmt: skip
        out = [f"  projected: {where}"]
        for key, (n, rate, src) in sorted(self.rates.items()):
            out.append(f"    {n} episodes at {key}: {rate:.3f} s each ({src})")
        return out


def _hms(s: float) -> str:
    s = int(round(s))
    if s >= 3600:
        return f"{s // 3600} h {s % 3600 // 60:02d} min"
    return f"{s // 60} min {s % 60:02d} s" if s >= 60 else f"{s} s"


def project(cfg, episodes: Iterable[tuple[str, float]], stage: str = "evaluate") -> Projection:
    """`episodes`: (world name, time limit) per episode to run. `stage` names the rate
    family: evaluate:<world>@<limit> (sweeps), collect@<limit>, static@<limit>."""
    from navtuner_cli.config import runs_dir
    from navtuner_cli.pipelines.study.rates import local_workers, rate_of, rates

    counts = Counter(
        (f"{stage}:{w}@{t:g}" if stage == "evaluate" else f"{stage}@{t:g}") for w, t in episodes
    )
    table = rates(runs_dir(cfg))
    used, total = {}, 0.0
    for key, n in counts.items():
        rate, src = rate_of(key, table)
        used[key] = (n, rate, src)
        total += n * rate
    return Projection(sum(counts.values()), local_workers(cfg), total, used)


def cells_episodes(cells) -> list[tuple[str, float]]:
    """(world, time limit) of each planned cell."""
    return [(c.spec.world.name, float(c.spec.episode.timeout)) for c in cells]
