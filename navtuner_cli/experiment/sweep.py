"""The sweep engine: validate a sweep, then run its episodes into runs/<sweep.name>/.

A sweep is planned first (`plan_sweep`: compose the config and every grid cell,
check the name, the runs directory, the episode function, the executor and any
earlier run of the same name) without writing anything; only then `execute`
creates the run directory:

    runs/<name>/config.yaml    the resolved config
    runs/<name>/meta.json      code_version, created, command, n_episodes, config_hash
    runs/<name>/ledger.sqlite  one record per finished episode (see ledger.py)
    runs/<name>/sweep.log      one line per episode

The sweep's identity is a hash of its resolved config without `executor`,
`paths` and `sweep.name`, so the same sweep run with other workers resumes.
Hydra multirun (`run_multirun`) gives each job its own folder
runs/<name>/<swept overrides>/ with the same layout; Hydra's own files go to
runs/<name>/.hydra/.
"""

from __future__ import annotations

import dataclasses
import hashlib
import json
import os
import re
import shutil
import sqlite3
import subprocess
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from datetime import UTC, datetime
from pathlib import Path

from navtuner_cli import atomic
from navtuner_cli.config import (
    check_sweep_name,
    compose,
    conf_dir,
    error_line,
    normalize_overrides,
    runs_dir,
    tuner_file_options,
    with_tuner_files,
)
from navtuner_cli.errors import NavTunerError
from navtuner_cli.experiment.cells import Cell, expand
from navtuner_cli.experiment.executors import make_executor, resolve_fn
from navtuner_cli.experiment.ledger import LEDGER_NAME, Ledger
from navtuner_cli.progress import progress_bar
from navtuner_cli.runfolder import CONFIG_NAME, HYDRA_DIR, LOG_NAME, META_NAME  # noqa: F401 - re-exported
from navtuner_cli.spec import without_added_defaults

# Sections that say where and how a sweep runs, not what it computes.
_NOT_IDENTITY = ("executor", "paths", "hydra", "collect", "static")


@dataclass
class SweepPlan:
    """A validated sweep, ready to run; nothing has been written yet."""

    name: str
    cfg: object  # the composed DictConfig
    overrides: list[str]
    run_dir: Path
    cells: list[Cell]
    todo: list[Cell]
    skipped: int
    config_hash: str
    state: str  # new | resume | replace
    executor: object = None


@dataclass
class SweepReport:
    name: str
    run_dir: Path
    total: int
    ran: int
    skipped: int
    errors: int
    done_total: int  # done records in the ledger after the run
    successes_total: int
    wall_time: float
    executor: str = ""
    error_keys: list[str] = field(default_factory=list)

    @property
    def success_rate(self) -> float:
        return self.successes_total / self.done_total if self.done_total else float("nan")

    def summary(self) -> str:
        sr = f"{self.success_rate:.1%}" if self.done_total else "n/a"
        return (
            f"sweep {self.name}: {self.total} episodes, {self.ran - self.errors} done, "
            f"{self.skipped} skipped, {self.errors} errors; SR {sr} over {self.done_total} done"
            f" [{self.wall_time:.1f} s] -> {self.run_dir}"
        )


def config_hash(cfg) -> str:
    """Identity of a sweep: its resolved config without executor, paths, hydra, sweep.name."""
    from omegaconf import OmegaConf

    # Fields added to the schema later leave the hash while "absent", as in an episode's
    # key: an older sweep still resumes.
    data = without_added_defaults(OmegaConf.to_container(cfg, resolve=True))
    for name in _NOT_IDENTITY:
        data.pop(name, None)
    data.get("sweep", {}).pop("name", None)
    blob = json.dumps(data, sort_keys=True, separators=(",", ":"), default=str)
    return hashlib.sha256(blob.encode()).hexdigest()[:16]


def plan_sweep(
    overrides: Sequence[str] = (),
    *,
    run_dir: Path | None = None,
    force: bool = False,
    retry_errors: bool = False,
    connect: bool = True,
    job_axes: dict | None = None,
    note: Callable[[str], None] | None = None,
) -> SweepPlan:
    """Validate a sweep completely, writing nothing. Raises NavTunerError (one line).

    `job_axes` (a multirun job's swept overrides) are recorded with every cell's axes;
    `note` gets, once per tuner, the line naming the file it reads and where it came from.
    """
    overrides = normalize_overrides(overrides)
    cfg = compose(overrides)
    name = check_sweep_name(str(cfg.sweep.name))
    resolve_fn(str(cfg.sweep.episode_fn))
    cells = expand(cfg, overrides)
    if job_axes:
        cells = [dataclasses.replace(c, axes={**job_axes, **c.axes}) for c in cells]
    root = runs_dir(cfg)
    options = tuner_file_options(cfg, note)
    resolved: dict = {}
    for i, c in enumerate(cells):
        k = repr(c.spec.tuner)
        if k not in resolved:
            resolved[k] = with_tuner_files(c.spec, root, **options).tuner
        if resolved[k] != c.spec.tuner:
            cells[i] = dataclasses.replace(c, spec=dataclasses.replace(c.spec, tuner=resolved[k]))
    run_dir = Path(run_dir) if run_dir is not None else root / name
    check_writable(run_dir)
    h = config_hash(cfg)
    state, done, errors = _existing(run_dir, name, h, force)
    skip = done | (set() if retry_errors else errors)
    todo = [c for c in cells if c.key not in skip]
    executor = make_executor(cfg.executor) if connect else None
    return SweepPlan(
        name=name,
        cfg=cfg,
        overrides=overrides,
        run_dir=run_dir,
        cells=cells,
        todo=todo,
        skipped=len(cells) - len(todo),
        config_hash=h,
        state=state,
        executor=executor,
    )


def world_order(cells: list) -> list:
    """The cells with those of one world (`episode.world_key`) next to each other, in
    the order each world first appears: a worker then builds a world once for all
    the tuners and parameters run on it (`episode.episode_world`)."""
    from navtuner_cli.experiment.episode import world_key

    first: dict[str, int] = {}
    keys = [first.setdefault(world_key(c.spec), i) for i, c in enumerate(cells)]
    order = sorted(range(len(cells)), key=keys.__getitem__)  # stable within a world
    return [cells[i] for i in order]


def execute(plan: SweepPlan, *, quiet: bool = False, command: str = "") -> SweepReport:
    """Run a planned sweep; every finished episode is recorded as it arrives."""
    if plan.executor is None:
        plan.executor = make_executor(plan.cfg.executor)
    run_dir = plan.run_dir
    t0 = time.perf_counter()
    created = first_missing(run_dir)
    try:
        if plan.state == "replace":
            shutil.rmtree(run_dir)
        run_dir.mkdir(parents=True, exist_ok=True)
        ledger = Ledger(run_dir)
        ledger.set_meta("config_hash", plan.config_hash)
        ledger.set_meta("name", plan.name)
        _write_files(plan, command)
        log = open(run_dir / LOG_NAME, "a", buffering=1)
    except (OSError, sqlite3.Error, NavTunerError) as exc:
        plan.executor.close()
        if created is not None:
            shutil.rmtree(created, ignore_errors=True)
        reason = getattr(exc, "strerror", None) or error_line(exc)
        raise NavTunerError(f"cannot write the run directory {run_dir}: {reason}") from None

    fn_path = str(plan.cfg.sweep.episode_fn)
    by_key = {c.key: c for c in plan.todo}
    items = [(c.key, c.spec.to_dict()) for c in world_order(plan.todo)]
    specs = dict(items)
    desc = plan.executor.describe()
    log.write(
        f"{_now()} start {plan.name}: {len(plan.cells)} episodes, {plan.skipped} already recorded,"
        f" {len(items)} to run on {desc}\n"
    )
    ran = errors = successes = 0
    error_keys: list[str] = []
    progress, task = _progress(plan, quiet, len(items))
    try:
        _compile_first(plan, fn_path, progress, log)
        for out in plan.executor.map(fn_path, items):
            cell = by_key[out["key"]]
            result = out["result"]
            if result is not None:
                result.setdefault("wall_time", out["wall_time"])
            ledger.record(
                cell.key, axes=cell.axes, spec=specs[cell.key], result=result, error=out["error"]
            )
            ran += 1
            if out["status"] == "error":
                errors += 1
                error_keys.append(cell.key)
                last = out["error"].strip().splitlines()[-1]
                log.write(f"{_now()} error {cell.key} {_axes_str(cell.axes)}: {last}\n")
            else:
                outcome = result.get("outcome", "")
                successes += outcome == "success"
                log.write(
                    f"{_now()} done {cell.key} {_axes_str(cell.axes)}: {outcome}"
                    f" ({out['wall_time']:.2f} s)\n"
                )
            if progress is not None:
                finished = ran - errors
                sr = f"{successes / finished:.0%}" if finished else "-"
                progress.update(task, advance=1, sr=sr, errors=errors)
    finally:
        if progress is not None:
            progress.stop()
        plan.executor.close()
        done_total, successes_total = _ledger_totals(ledger)
        ledger.close()
        report = SweepReport(
            name=plan.name,
            run_dir=run_dir,
            total=len(plan.cells),
            ran=ran,
            skipped=plan.skipped,
            errors=errors,
            done_total=done_total,
            successes_total=successes_total,
            wall_time=time.perf_counter() - t0,
            executor=desc,
            error_keys=error_keys,
        )
        log.write(f"{_now()} end {report.summary()}\n")
        log.close()
    return report


def _compile_first(plan: SweepPlan, fn_path: str, progress, log) -> None:
    """Before parallel workers start, compile the kernels once here (see
    `kernels.compile_kernels`), for the package's own episode functions."""
    from navtuner_cli.experiment.executors import LocalExecutor
    from navtuner_cli.experiment.kernels import compile_kernels

    ex = plan.executor
    if not (
        isinstance(ex, LocalExecutor) and ex.n_jobs > 1 and len(plan.todo) > 1
    ) or not fn_path.startswith("navtuner_cli."):
        return
    from navtuner_cli import _kernel_cache

    if _kernel_cache.is_warm():
        return
    if progress is not None:
        progress.console.print(
            f"compiling the navigation kernels once, on {ex.n_jobs} cores, before the workers"
            " start (the first run after an install or an update)"
        )
    t0 = time.perf_counter()
    if compile_kernels(plan.todo[0].spec, workers=ex.n_jobs):
        log.write(f"{_now()} compiled the kernels in {time.perf_counter() - t0:.1f} s\n")


def run_sweep(
    overrides: Sequence[str] = (),
    *,
    force: bool = False,
    retry_errors: bool = False,
    quiet: bool = False,
    command: str = "",
    note: Callable[[str], None] | None = None,
) -> SweepReport:
    """Plan and run one sweep (the `navtuner sweep` command without -m)."""
    plan = plan_sweep(overrides, force=force, retry_errors=retry_errors, note=note)
    return execute(plan, quiet=quiet, command=command)


# --- Hydra multirun --------------------------------------------------------------------


def run_multirun(
    overrides: Sequence[str],
    *,
    force: bool = False,
    retry_errors: bool = False,
    quiet: bool = False,
    command: str = "",
    note: Callable[[str], None] | None = None,
) -> list[SweepReport]:
    """One sweep per combination of the swept overrides, launched by Hydra's launcher.

    Every job is planned (validated) before Hydra starts, so a bad combination
    fails with nothing written; `note` gets the tuner file lines of that planning.
    """
    from hydra._internal.core_plugins.basic_sweeper import BasicSweeper
    from hydra.core.override_parser.overrides_parser import OverridesParser

    overrides = normalize_overrides(overrides)
    try:
        parsed = OverridesParser.create().parse_overrides(overrides)
    except Exception as exc:
        raise NavTunerError(error_line(exc)) from None
    hydra_ovs = [p.input_line for p in parsed if p.is_hydra_override()]
    task_parsed = [p for p in parsed if not p.is_hydra_override()]
    swept = sorted({p.key_or_group for p in task_parsed if p.is_sweep_override()})
    jobs = BasicSweeper.split_arguments(task_parsed, None)[0]

    roots = set()
    for job in jobs:
        cfg = compose([*job, *hydra_ovs])
        root = runs_dir(cfg) / check_sweep_name(str(cfg.sweep.name))
        roots.add(root)
        if (root / LEDGER_NAME).exists() and not force:
            raise NavTunerError(
                f"sweep {cfg.sweep.name!r} exists in {root} as a single sweep:"
                " use a new name or --force"
            )
        plan = plan_sweep(
            [*job, *hydra_ovs],
            run_dir=root / job_dirname(job, swept),
            force=force,
            retry_errors=retry_errors,
            note=note,
        )
        plan.executor.close()
    if force:
        for root in roots:
            if root.exists():
                shutil.rmtree(root)

    from hydra import version
    from hydra._internal.hydra import Hydra
    from hydra._internal.utils import create_config_search_path
    from hydra.core.global_hydra import GlobalHydra

    from navtuner_cli.config import register_schema

    register_schema()
    version.setbase("1.3")
    GlobalHydra.instance().clear()
    task = JobTask(swept=swept, retry_errors=retry_errors, quiet=quiet, command=command)
    try:
        hydra = Hydra.create_main_hydra2(
            task_name="navtuner_sweep",
            config_search_path=create_config_search_path(str(conf_dir())),
        )
        returns = hydra.multirun(config_name="config", task_function=task, overrides=overrides)
        reports = []
        for batch in returns:
            for ret in batch:
                reports.append(ret.return_value)  # re-raises a failed job's exception
    finally:
        GlobalHydra.instance().clear()
    return reports


@dataclass
class JobTask:
    """The task a Hydra launcher runs per job; picklable for process launchers."""

    swept: list[str]
    retry_errors: bool = False
    quiet: bool = False
    command: str = ""

    def __call__(self, cfg) -> SweepReport:
        from hydra.core.hydra_config import HydraConfig

        job_overrides = list(HydraConfig.get().overrides.task)
        run_dir = runs_dir(cfg) / str(cfg.sweep.name) / job_dirname(job_overrides, self.swept)
        plan = plan_sweep(
            job_overrides,
            run_dir=run_dir,
            retry_errors=self.retry_errors,
            job_axes=job_axes(job_overrides, self.swept),
        )
        quiet = self.quiet or HydraConfig.get().launcher._target_.split(".")[-1] != "BasicLauncher"
        return execute(plan, quiet=quiet, command=self.command)


_UNSAFE = re.compile(r"[^A-Za-z0-9_.,=+-]")


def job_dirname(job_overrides: Sequence[str], swept: Sequence[str]) -> str:
    """The folder of one multirun job: its swept overrides, `k=v,k=v`, path-safe."""
    parts = []
    for ov in job_overrides:
        key, _, value = ov.partition("=")
        if key.lstrip("+~") in swept:
            parts.append(f"{key.lstrip('+~')}={value}")
    name = _UNSAFE.sub("_", ",".join(sorted(parts))) or "job"
    return "job" + name if name.startswith(".") else name


def job_axes(job_overrides: Sequence[str], swept: Sequence[str]) -> dict:
    """The swept overrides of one multirun job as {key: value}, e.g. {"tuner": "oracle"}."""
    from hydra.core.override_parser.overrides_parser import OverridesParser

    parser = OverridesParser.create()
    out = {}
    for ov in job_overrides:
        parsed = parser.parse_override(ov)
        if parsed.key_or_group in swept:
            out[parsed.key_or_group] = parsed.value()
    return out


# --- helpers ------------------------------------------------------------------------


def check_writable(run_dir: Path) -> None:
    """The run directory exists as a writable folder or can be created."""
    probe = Path(os.path.abspath(run_dir))
    while not probe.exists():
        if probe.parent == probe:
            break
        probe = probe.parent
    if not probe.is_dir():
        raise NavTunerError(f"runs directory not writable: {probe} is not a directory")
    if not os.access(probe, os.W_OK | os.X_OK):
        raise NavTunerError(f"runs directory not writable: {probe}")


def check_group_root(root: Path, what: str, option: str) -> Path:
    """The folder of a group of sweeps (`what`: "a collection", "a static search"):
    writable, a directory if it exists, and not a single sweep's folder. `option`
    names the config key that chose it."""
    check_writable(root)
    if root.exists() and not root.is_dir():
        raise NavTunerError(f"{root} exists and is not a directory")
    if (root / LEDGER_NAME).exists():
        raise NavTunerError(f"{root} holds a sweep, not {what}: use another {option}")
    return root


def _existing(run_dir: Path, name: str, h: str, force: bool) -> tuple[str, set, set]:
    """State of an earlier run in run_dir: (new|resume|replace, done keys, error keys)."""
    if not run_dir.exists():
        return "new", set(), set()
    if not run_dir.is_dir():
        raise NavTunerError(f"{run_dir} exists and is not a directory")
    refuse = f"sweep {name!r} exists in {run_dir} with a different config: use a new name or --force"
    if (run_dir / LEDGER_NAME).is_file():
        with Ledger(run_dir, create=False) as ledger:
            stored = ledger.get_meta("config_hash")
            done, errors = ledger.keys("done"), ledger.keys("error")
        if stored == h or (stored is None and not done and not errors):
            return "resume", done, errors
        if force:
            return "replace", set(), set()
        raise NavTunerError(refuse)
    if any(p.name != HYDRA_DIR for p in run_dir.iterdir()):
        if force:
            return "replace", set(), set()
        raise NavTunerError(refuse)
    return "resume", set(), set()


def first_missing(path: Path) -> Path | None:
    """The top-most folder that creating `path` would make (None if it exists)."""
    path = Path(os.path.abspath(path))
    if path.exists():
        return None
    while not path.parent.exists():
        path = path.parent
    return path


def _write_files(plan: SweepPlan, command: str) -> None:
    from omegaconf import OmegaConf

    from navtuner_cli import __version__

    meta_path = plan.run_dir / META_NAME
    created = _now()
    if plan.state == "resume" and meta_path.is_file():
        try:
            created = json.loads(meta_path.read_text()).get("created", created)
        except (OSError, ValueError):
            pass
    meta = {
        "name": plan.name,
        "code_version": _code_version(__version__),
        "created": created,
        "updated": _now(),
        "command": command or " ".join(["navtuner", "sweep", *plan.overrides]),
        "n_episodes": len(plan.cells),
        "config_hash": plan.config_hash,
        "overrides": plan.overrides,
    }
    config_text = OmegaConf.to_yaml(plan.cfg, resolve=True)
    atomic.write_text(plan.run_dir / CONFIG_NAME, config_text, fsync=True)
    atomic.write_text(meta_path, json.dumps(meta, indent=2) + "\n", fsync=True)


def _code_version(version: str) -> str:
    here = Path(__file__).resolve().parent
    try:
        sha = subprocess.run(
            ["git", "-C", str(here), "rev-parse", "--short", "HEAD"],
            capture_output=True,
            text=True,
            timeout=5,
        ).stdout.strip()
    except (OSError, subprocess.SubprocessError):
        sha = ""
    return f"{version}+g{sha}" if sha else version


def _ledger_totals(ledger: Ledger) -> tuple[int, int]:
    counts = ledger.outcome_counts()
    return sum(counts.values()), counts.get("success", 0)


def _axes_str(axes: dict) -> str:
    return " ".join(f"{k}={v}" for k, v in axes.items())


def _now() -> str:
    return datetime.now(UTC).isoformat(timespec="seconds")


def _progress(plan: SweepPlan, quiet: bool, n: int):
    progress, task = progress_bar(plan.name, n, quiet, {"sr": "SR", "errors": "errors"})
    if progress is not None:
        progress.update(task, errors=0)
    return progress, task
