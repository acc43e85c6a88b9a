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
        where = (f"{hms(self.wall_s)} here ({self.workers} local workers)" if self.workers
                 else f"{hms(self.worker_s)} of one dask worker (divide by the cluster's size)")  # fmt: skip
        out = [f"  projected: {where}"]
        for key, (n, rate, src) in sorted(self.rates.items()):
            out.append(f"    {n} episodes at {key}: {rate:.3f} s each ({src})")
        return out


def hms(s: float) -> str:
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


def sweep_plan_text(overrides: list[str], *, retry_errors: bool = False, force: bool = False) -> str:
    """What `navtuner sweep` would run: its grid, what is done, what is left, how long."""
    from navtuner_cli.experiment.cells import axes_of
    from navtuner_cli.experiment.sweep import plan_sweep

    p = plan_sweep(overrides, retry_errors=retry_errors, force=force, connect=False)
    seeds = len({c.axes.get("seed") for c in p.cells})
    lines = [
        f"sweep {p.name}: {len(p.cells)} episodes ({len(p.cells) // max(seeds, 1)} cells x "
        f"{seeds} seeds), {p.skipped} done, {len(p.todo)} to run -> {p.run_dir}"
        + (" (replacing the sweep there)" if p.state == "replace" else "")
    ]
    for key, values in axes_of(p.cfg).items():
        lines.append(f"  {key}: {values}")
    lines += project(p.cfg, cells_episodes(p.todo)).lines()
    return "\n".join(lines)


def collect_plan_text(overrides: list[str], *, retry_errors: bool = False, force: bool = False) -> str:
    """What `navtuner collect` would run: per parameter its sweep, and how long."""
    from navtuner_cli.pipelines.collection import plan_collect

    p = plan_collect(overrides, retry_errors=retry_errors, force=force, connect=False)
    total = sum(len(sw.cells) for _, sw in p.sweeps)
    todo = [c for _, sw in p.sweeps for c in sw.todo]
    lines = [f"collect {p.name}: {total} episodes, {total - len(todo)} done, {len(todo)} to run "
             f"-> {p.run_dir}"]  # fmt: skip
    for param, sw in p.sweeps:
        lines.append(f"  {param}: {len(p.bins[param])} bins x {len(p.rhos)} rho x {p.runs} runs "
                     f"= {len(sw.cells)} episodes, {len(sw.todo)} to run")  # fmt: skip
    lines += project(p.sweeps[0][1].cfg, cells_episodes(todo), stage="collect").lines()
    return "\n".join(lines)


def static_plan_text(overrides: list[str], *, force: bool = False) -> str:
    """What `navtuner tune-static` would run: its studies, and at most how long (a
    setting drawn twice, or already in a study's ledger, costs nothing)."""
    from navtuner_cli.pipelines.static_search import most_episodes, plan_static

    p = plan_static(overrides, force=force, connect=False)
    s = p.settings
    n_seeds = len(s["seeds"])
    lines = [f"tune-static {p.name} ({s['space']}, {s['per']}): {len(p.studies)} studies x "
             f"{s['trials']} trials x {n_seeds} seeds (from {s['seeds'][0]}) -> {p.root}"]  # fmt: skip
    episodes = []
    for st in p.studies:
        n = most_episodes(s, st.fractions)
        timeout = s["timeout"] if s["timeout"] is not None else float(st.plan.cfg.episode.timeout)
        episodes += [(st.world, timeout)] * n
        lines.append(f"  {st.name}: {st.world} at {st.fractions}: at most {n} episodes")
    proj = project(p.studies[0].plan.cfg, episodes, stage="static")
    lines += [ln.replace("projected:", "projected, at most:", 1) for ln in proj.lines()]
    return "\n".join(lines)
