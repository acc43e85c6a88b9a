"""Batch collection (REFERENCE section 5): single-coordinate sweeps -> samples + best values.

For every parameter of `collect.parameters` one sweep runs through the sweep
engine (same ledger, resume, executors) into runs/<collect.name>/<parameter>/:
its grid is `obstacles.rho` x the parameter's bins (`tuner=fixed`, the other
parameters at the planner's values, DV), `collect.runs` seeds each, in
uniform-density mazes with `collect.obstacles` obstacles. The same seeds are
used in every cell, so the bins of one rho are compared on the same start,
goal and obstacles.

Each episode runs `learn.dataset.collect_episode`, which records the tuner observation every
`episode.tuner_period` (2 s) into its ledger record (see `learn.dataset`).
After the sweeps:

    runs/<name>/dataset.npz        one row per sample (learn.dataset.export)
    runs/<name>/best_values.json   per rho the best bin of each parameter:
                                   highest SR, ties by mean path length then mean
                                   time (analysis.value_selection / analysis.metrics)
    runs/<name>/best_values.png    the best-value curves (paper Fig. 4)

Rerunning the same collection skips finished episodes and rewrites the three
outputs from all records, so an interrupted collection resumes where it stopped.
"""

from __future__ import annotations

import time
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path

from navtuner_cli import params as P
from navtuner_cli.errors import NavTunerError
from navtuner_cli.runfolder import BEST_VALUES_FILE  # noqa: F401 - re-exported
from navtuner_cli.runfolder import BEST_VALUES_STEM as FIGURE_STEM

# Keys the collection sets itself; a user override of them would silently
# change what the best values mean.
_OWNED_PREFIXES = ("tuner", "sweep", "seed")
_OWNED_KEYS = ("obstacles.rho", "obstacles.count", "obstacles.fraction", "obstacles.placement")


# ------------------------------------------------------------------ planning


@dataclass
class CollectPlan:
    """A validated collection: one planned sweep per parameter; nothing written yet."""

    name: str
    run_dir: Path
    parameters: list[str]
    rhos: list[float]
    bins: dict[str, list]
    runs: int
    sweeps: list  # [(parameter, SweepPlan)]
    overrides: list[str]

    @property
    def n_episodes(self) -> int:
        return sum(len(plan.cells) for _, plan in self.sweeps)

    @property
    def n_todo(self) -> int:
        return sum(len(plan.todo) for _, plan in self.sweeps)


@dataclass
class CollectReport:
    name: str
    run_dir: Path
    sweeps: list  # [(parameter, SweepReport)]
    dataset: Path
    n_samples: int
    best_values: Path
    figure: Path
    table: dict
    wall_time: float
    errors: int = 0
    lines: list[str] = field(default_factory=list)

    def summary(self) -> str:
        return "\n".join(self.lines)


def normalize_overrides(overrides: Sequence[str]) -> list[str]:
    """Let `collect.bins.PARAM=[...]` add a parameter's bin list (a free-form dict)."""
    out = []
    for ov in overrides:
        if ov.startswith("collect.bins=") or ov.startswith("collect.bins."):
            ov = "++" + ov
        out.append(ov)
    return out


_OWNED_MESSAGE = (
    "`navtuner collect` sets {key} itself (tuner=fixed, sweep grid, seeds, "
    "uniform obstacles): drop the override and use collect.* instead"
)


def collect_settings(cfg) -> dict:
    """The `collect` section of a composed config, checked (NavTunerError on bad values)."""
    from omegaconf import OmegaConf

    from navtuner_cli.config import check_sweep_name

    c = OmegaConf.to_container(cfg.collect, resolve=True)
    name = check_sweep_name(str(c["name"]))
    params = list(c["parameters"] or [])
    if not params:
        raise NavTunerError("collect.parameters is empty: name at least one parameter")
    for p in params:
        if p not in P.NAMES:
            raise NavTunerError(
                f"collect.parameters: unknown parameter {p!r}; known: {', '.join(P.NAMES)}"
            )
    if len(set(params)) != len(params):
        raise NavTunerError("collect.parameters lists a parameter twice")
    # Types and ranges (runs, obstacles, timeout, each rho) are checked with the rest
    # of the config (config.RULES); what is left is how the values go together.
    rhos = list(c["rhos"])
    if len(set(rhos)) != len(rhos):
        raise NavTunerError("collect.rhos lists a spacing twice")
    rhos = sorted(float(r) for r in rhos)
    runs = c["runs"]
    timeout = c["timeout"]
    bins_cfg = c.get("bins") or {}
    for p in bins_cfg:
        if p not in P.NAMES:
            raise NavTunerError(
                f"collect.bins: unknown parameter {p!r}; known: {', '.join(P.NAMES)}"
            )
    bins = {}
    for p in params:
        chosen = bins_cfg.get(p)
        if chosen is None:
            bins[p] = [P.bin_value(p, i) for i in range(len(P.BINS[p]))]
            continue
        if not isinstance(chosen, list) or not chosen:
            raise NavTunerError(f"collect.bins.{p} must be a non-empty list of {p} bins")
        idx = [P.bin_index(p, v) for v in chosen]  # refuses values off the bins
        if len(set(idx)) != len(idx):
            raise NavTunerError(f"collect.bins.{p} lists a bin twice")
        bins[p] = [P.bin_value(p, i) for i in sorted(idx)]
    return {
        "name": name,
        "parameters": params,
        "rhos": rhos,
        "runs": runs,
        "seed_start": int(c["seed_start"]),
        "obstacles": int(c["obstacles"]),
        "timeout": None if timeout is None else float(timeout),
        "bins": bins,
        "episode_fn": str(c["episode_fn"]),
    }


def sweep_overrides(overrides: Sequence[str], s: dict, param: str) -> list[str]:
    """The sweep-engine overrides of the single-coordinate sweep of `param`."""
    from navtuner_cli.experiment.cells import format_value

    axes = {"obstacles.rho": s["rhos"], f"tuner.params.{param}": s["bins"][param]}
    ovs = [
        *overrides,
        "tuner=fixed",
        f"sweep.name={s['name']}",
        "sweep.axes=" + format_value(axes),
        f"sweep.seeds={s['runs']}",
        f"sweep.seed_start={s['seed_start']}",
        f"sweep.episode_fn={format_value(s['episode_fn'])}",
        "obstacles.placement=uniform",
        f"obstacles.count={s['obstacles']}",
        # Each sweep's identity covers its own parameter only, so adding a
        # parameter to a collection later resumes the sweeps already done.
        f"collect.parameters=[{param}]",
    ]
    if s["timeout"] is not None:
        ovs.append(f"episode.timeout={format_value(s['timeout'])}")
    return ovs


def plan_collect(
    overrides: Sequence[str] = (),
    *,
    force: bool = False,
    retry_errors: bool = False,
    connect: bool = True,
) -> CollectPlan:
    """Validate a whole collection (every sweep, every cell), writing nothing."""
    from navtuner_cli.config import compose, refuse_owned, runs_dir
    from navtuner_cli.experiment.cells import axes_of
    from navtuner_cli.experiment.executors import make_executor
    from navtuner_cli.experiment.sweep import check_group_root, plan_sweep

    overrides = normalize_overrides(overrides)
    refuse_owned(overrides, _OWNED_PREFIXES, _OWNED_KEYS, _OWNED_MESSAGE)
    cfg = compose(overrides)
    s = collect_settings(cfg)
    root = check_group_root(runs_dir(cfg) / s["name"], "a collection", "collect.name")
    sweeps = []
    for param in s["parameters"]:
        plan = plan_sweep(
            sweep_overrides(overrides, s, param),
            run_dir=root / param,
            force=force,
            retry_errors=retry_errors,
            connect=False,
        )
        extra = sorted(set(axes_of(plan.cfg)) - {"obstacles.rho", f"tuner.params.{param}"})
        if extra:
            raise NavTunerError(
                f"the config adds sweep axes {extra} (an experiment preset?); "
                "a collection varies only rho and one parameter"
            )
        sweeps.append((param, plan))
    if connect and sweeps:
        # Reach a dask scheduler now, so a wrong address fails before anything is written.
        sweeps[0][1].executor = make_executor(cfg.executor)
    return CollectPlan(
        name=s["name"],
        run_dir=root,
        parameters=s["parameters"],
        rhos=s["rhos"],
        bins=s["bins"],
        runs=s["runs"],
        sweeps=sweeps,
        overrides=list(overrides),
    )


# ------------------------------------------------------------------ running


def run_collect(
    overrides: Sequence[str] = (),
    *,
    force: bool = False,
    retry_errors: bool = False,
    quiet: bool = False,
    command: str = "",
) -> CollectReport:
    """Plan, run every sweep, then write dataset.npz, best_values.json and the figure."""
    plan = plan_collect(overrides, force=force, retry_errors=retry_errors)
    return execute_collect(plan, quiet=quiet, command=command)


def execute_collect(plan: CollectPlan, *, quiet: bool = False, command: str = "") -> CollectReport:
    from navtuner_cli.experiment.sweep import execute

    t0 = time.perf_counter()
    reports = []
    # `execute` closes each sweep's executor, a connected one included.
    for param, sweep in plan.sweeps:
        reports.append((param, execute(sweep, quiet=quiet, command=command)))
    return finish(plan, reports, time.perf_counter() - t0)


def write_outputs(run_dir: Path, parameters) -> tuple[Path, int, Path, Path, dict]:
    """dataset.npz, best_values.json and best_values.png from the ledgers of `parameters`."""
    import analysis
    from analysis import figures, value_selection
    from navtuner_cli.learn import dataset

    data_path, n = dataset.export(run_dir, parameters)
    df = analysis.load([run_dir / p for p in parameters])
    table = value_selection.build(df, list(parameters))
    bv_path = value_selection.write(run_dir / BEST_VALUES_FILE, table)
    fig = figures.best_values(table)
    (fig_path,) = figures.save(fig, run_dir / FIGURE_STEM, formats=("png",))
    return data_path, n, bv_path, fig_path, table


def finish(plan: CollectPlan, reports, wall: float) -> CollectReport:
    data_path, n, bv_path, fig_path, table = write_outputs(plan.run_dir, plan.parameters)
    errors = sum(r.errors for _, r in reports)
    lines = [f"{param}: {r.summary()}" for param, r in reports]
    done = sum(r.done_total for _, r in reports)
    lines.append(f"dataset: {n} samples from {done} episodes -> {data_path}")
    for i, rho in enumerate(table["rhos"]):
        best = ", ".join(
            f"{P.SYMBOLS[p]} {table['parameters'][p]['best'][i]:g}" for p in table["parameters"]
        )
        lines.append(f"best values at rho {rho:g} m: {best}")
    for p, entry in table["parameters"].items():
        failed = sorted(
            {c["rho"] for c in entry["candidates"]}
            - {c["rho"] for c in entry["candidates"] if c["sr"] > 0}
        )
        if failed:
            # Every bin tied at SR 0: the pick is the tie-break's smallest value, not a finding.
            at = ", ".join(f"{r:g}" for r in failed)
            lines.append(
                f"warning: no {P.SYMBOLS[p]} bin succeeded at rho {at} m;"
                " its best value there is the smallest bin"
            )
    lines.append(f"best values -> {bv_path}; figure -> {fig_path} [{wall:.1f} s]")
    return CollectReport(
        name=plan.name,
        run_dir=plan.run_dir,
        sweeps=reports,
        dataset=data_path,
        n_samples=n,
        best_values=bv_path,
        figure=fig_path,
        table=table,
        wall_time=wall,
        errors=errors,
        lines=lines,
    )
