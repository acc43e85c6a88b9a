"""The static tuning baseline: the best fixed parameters per scene, by Bayesian optimisation.

`navtuner tune-static` runs one optuna study (TPE) per search cell: a world
(`static.per=world`, pooling `static.levels`) or a (world, level) pair
(`static.per=level`). A trial is one fixed setting of the parameters of
`static.space`, drawn on their bins (as bin indices, so TPE sees their order),
run on the same training seeds `static.seeds` at every level of the cell.
Its objective is the success rate plus the mean SPL / (n + 1), n the number of
episodes: any higher success rate wins, SPL only breaks ties. The first trial
of every study is DV, the planner's configured values.

Trials are evaluated `static.batch` at a time: TPE (with a constant liar for
the pending ones) proposes a batch, the batch's episodes go through the sweep
engine's executor (joblib locally, dask on a cluster) into the study's ledger,
then every trial is told its value. Episodes are identified by their spec, so
a setting drawn twice costs nothing the second time.

    runs/<name>/<study>/ledger.sqlite   every trial's episodes (a sweep ledger)
    runs/<name>/<study>/optuna.sqlite   the optuna storage of the study
    runs/<name>/<study>/config.yaml, meta.json, sweep.log
    runs/<name>/static_best.json        the best setting per study (navtuner_cli.policy.static_best)
    runs/<name>/static_trials.csv       every trial: parameters, objective, state
    runs/<name>/static_search.png       optimisation history and parameter importances

After a kill, a rerun loads the same studies: trials left running are
finished from the ledger (only their missing episodes run), and the study
continues to `static.trials` trials. A rerun with a larger `static.trials`
extends it.
"""

from __future__ import annotations

import dataclasses
import time
import warnings
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from datetime import UTC, datetime
from pathlib import Path

from navtuner_cli import atomic
from navtuner_cli import params as P
from navtuner_cli.errors import NavTunerError, first_line
from navtuner_cli.policy import static_best
from navtuner_cli.runfolder import STATIC_SEARCH_STEM as FIGURE_STEM
from navtuner_cli.runfolder import STORAGE_NAME, TRIALS_FILE  # noqa: F401 - re-exported

# Keys the search sets itself: the tuner is the trial's setting, the grid is
# the cell's levels and seeds, and the world comes from static.worlds.
_OWNED_PREFIXES = ("tuner", "sweep", "seed")
_OWNED_KEYS = ("world", "obstacles.count", "obstacles.fraction")
# What a study's stored identity must match for a rerun to continue it.
_IDENTITY = ("config_hash", "space", "names", "per", "fractions", "seeds")


def _is_int(x) -> bool:
    return isinstance(x, int) and not isinstance(x, bool)


def static_settings(cfg) -> dict:
    """The `static` section of a composed config (its values were checked against the
    config rule table when it was composed), as the search uses it."""
    from omegaconf import OmegaConf

    from navtuner_cli.experiment.executors import resolve_fn

    c = OmegaConf.to_container(cfg.static, resolve=True)
    name = str(c["name"])
    seeds = c["seeds"]
    if _is_int(seeds):
        seeds = list(range(c["seed_start"], c["seed_start"] + seeds))
    worlds = list(c["worlds"])
    levels = list(c["levels"])
    axes = dict(c.get("axes") or {})
    startup = c.get("startup")
    timeout = c["timeout"]
    try:
        resolve_fn(str(c["episode_fn"]))
    except NavTunerError as exc:
        raise NavTunerError(str(exc).replace("sweep.episode_fn", "static.episode_fn")) from None
    levels = sorted(float(f) for f in levels)
    if c["per"] == "level":
        cells = [(w, [f]) for w in worlds for f in levels]
    else:
        cells = [(w, levels) for w in worlds]
    return {
        "name": name,
        "space": c["space"],
        "names": list(P.space(c["space"])),
        "trials": c["trials"],
        "batch": c["batch"],
        "seeds": [int(s) for s in seeds],
        "per": c["per"],
        "cells": cells,
        "axes": axes,
        "sampler_seed": int(c["sampler_seed"]),
        "startup": int(startup) if startup is not None else min(10, max(2, c["trials"] // 3)),
        "timeout": None if timeout is None else float(timeout),
        "episode_fn": str(c["episode_fn"]),
    }


_OWNED_MESSAGE = (
    "`navtuner tune-static` sets {key} itself (the trial's fixed parameters, the "
    "seeds, the worlds and levels): drop the override and use static.* instead"
)


def most_episodes(s: dict, fractions) -> int:
    """The most episodes one study of settings `s` runs over `fractions`: every trial on
    every seed at every level and value of static.axes (a setting drawn twice, or already
    recorded, costs nothing)."""
    n = int(s["trials"]) * len(s["seeds"]) * len(fractions)
    for values in (s.get("axes") or {}).values():
        n *= len(values) if isinstance(values, list | tuple) else 1
    return n


def study_name(world: str, fractions: list[float], per: str) -> str:
    return world if per == "world" else f"{world}_f{fractions[0]:g}"


def study_overrides(overrides: Sequence[str], s: dict, world: str, fractions: list[float]):
    """The sweep-engine overrides of one study's base grid (DV, every level x seed)."""
    from navtuner_cli.experiment.cells import format_value

    ovs = [
        *overrides,
        f"world={world}",
        "tuner=fixed",
        f"sweep.name={study_name(world, fractions, s['per'])}",
        "sweep.axes=" + format_value({"obstacles.fraction": fractions, **s.get("axes", {})}),
        "sweep.seeds=" + format_value(s["seeds"]),
        f"sweep.episode_fn={format_value(s['episode_fn'])}",
    ]
    if s["timeout"] is not None:
        ovs.append(f"episode.timeout={format_value(s['timeout'])}")
    return ovs


@dataclass
class Study:
    name: str
    world: str
    fractions: list[float]
    plan: object  # the SweepPlan of its base grid
    identity: dict
    replace: bool = False  # --force over a study with another identity

    @property
    def run_dir(self) -> Path:
        return self.plan.run_dir

    @property
    def storage(self) -> str:
        return f"sqlite:///{(self.run_dir / STORAGE_NAME).resolve()}"


@dataclass
class StaticPlan:
    name: str
    root: Path
    settings: dict
    studies: list[Study]
    overrides: list[str]
    executor: object = None
    retry_errors: bool = False


@dataclass
class StaticReport:
    root: Path
    best: Path
    trials_csv: Path
    figure: Path | None
    entries: list[dict]
    ran: int = 0
    errors: int = 0
    wall_time: float = 0.0
    lines: list[str] = field(default_factory=list)

    def summary(self) -> str:
        return "\n".join(self.lines)


def _stored_identity(study: Study) -> dict | None:
    """The identity recorded in an existing study's storage, or None when there is none."""
    path = study.run_dir / STORAGE_NAME
    if not path.is_file():
        return None
    import optuna

    _quiet_optuna()
    try:
        names = optuna.study.get_all_study_names(study.storage)
        if study.name not in names:
            return None
        st = optuna.load_study(study_name=study.name, storage=study.storage)
    except Exception as exc:  # a damaged storage file
        raise NavTunerError(f"unreadable optuna storage {path}: {first_line(exc)}") from None
    stored = {k: st.user_attrs.get(k) for k in _IDENTITY}
    if "axes" in st.user_attrs:
        stored["axes"] = st.user_attrs["axes"]
    return stored


def plan_static(
    overrides: Sequence[str] = (),
    *,
    force: bool = False,
    retry_errors: bool = False,
    connect: bool = True,
) -> StaticPlan:
    """Validate a whole search (every study, its grid and storage), writing nothing."""
    from navtuner_cli.config import compose, normalize_overrides, refuse_owned, runs_dir
    from navtuner_cli.experiment.cells import axes_of
    from navtuner_cli.experiment.executors import make_executor
    from navtuner_cli.experiment.sweep import check_group_root, plan_sweep

    overrides = normalize_overrides(list(overrides))
    refuse_owned(overrides, _OWNED_PREFIXES, _OWNED_KEYS, _OWNED_MESSAGE)
    cfg = compose(overrides)
    s = static_settings(cfg)
    root = check_group_root(runs_dir(cfg) / s["name"], "a static search", "static.name")
    studies = []
    for world, fractions in s["cells"]:
        name = study_name(world, fractions, s["per"])
        plan = plan_sweep(
            study_overrides(overrides, s, world, fractions),
            run_dir=root / name,
            force=force,
            retry_errors=retry_errors,
            connect=False,
        )
        extra = sorted(set(axes_of(plan.cfg)) - {"obstacles.fraction", *s["axes"]})
        if extra:
            raise NavTunerError(
                f"the config adds sweep axes {extra} (an experiment preset?); a static "
                "search varies only the trial's parameters (problems: static.axes)"
            )
        identity = {
            "config_hash": plan.config_hash,
            "space": s["space"],
            "names": s["names"],
            "per": s["per"],
            "fractions": fractions,
            "seeds": s["seeds"],
        }
        if s["axes"]:  # recorded only when given: a search without extra axes reads as before
            identity["axes"] = s["axes"]
        study = Study(name, world, fractions, plan, identity)
        stored = _stored_identity(study)
        if stored is not None and stored != identity:
            if not force:
                diff = [k for k in (*_IDENTITY, "axes") if stored.get(k) != identity.get(k)]
                raise NavTunerError(
                    f"static study {name!r} in {study.run_dir} was run with other settings "
                    f"({', '.join(diff)}): use another static.name or --force"
                )
            study.replace = True
        if plan.state == "replace":
            study.replace = True
        studies.append(study)
    executor = make_executor(cfg.executor) if connect else None
    return StaticPlan(s["name"], root, s, studies, list(overrides), executor, retry_errors)


# ------------------------------------------------------------------ running


def _quiet_optuna() -> None:
    import optuna

    optuna.logging.set_verbosity(optuna.logging.WARNING)
    warnings.filterwarnings("ignore", category=optuna.exceptions.ExperimentalWarning)


def trial_params(trial_params_idx: dict, names: Sequence[str]) -> dict:
    """{parameter: value} of a trial's bin indices."""
    return {n: P.bin_value(n, int(trial_params_idx[n])) for n in names}


def _trial_cells(cells, values: dict):
    """The base grid with the trial's fixed parameters."""
    out = []
    for c in cells:
        tuner = dataclasses.replace(c.spec.tuner, params=dict(values))
        spec = dataclasses.replace(c.spec, tuner=tuner)
        axes = {**{f"tuner.params.{k}": v for k, v in values.items()}, **c.axes}
        out.append(dataclasses.replace(c, spec=spec, axes=axes))
    return out


def objective(outcomes: list[tuple[str, float]]) -> dict:
    """SR, mean SPL and the objective SR + SPL / (n + 1) of (outcome, spl) pairs."""
    n = len(outcomes)
    wins = sum(o == "success" for o, _ in outcomes)
    spl = sum(float(s or 0.0) for _, s in outcomes) / n
    return {
        "value": wins / n + spl / (n + 1),
        "sr": wins / n,
        "spl": spl,
        "successes": wins,
        "episodes": n,
    }


def _load_study(study: Study, s: dict):
    import optuna

    _quiet_optuna()
    st = optuna.create_study(
        study_name=study.name,
        storage=study.storage,
        direction="maximize",
        load_if_exists=True,
    )
    if not st.user_attrs:
        for k, v in study.identity.items():
            st.set_user_attr(k, v)
        st.set_user_attr("wall_time_s", 0.0)
        st.enqueue_trial(
            {n: P.bin_index(n, getattr(P.DEFAULTS, n)) for n in s["names"]},
            user_attrs={"dv": True},
        )
    return st


def _sampler(s: dict, done: int):
    import optuna

    # Reseeded from the history length, so a resumed study does not redraw its
    # first random trials.
    return optuna.samplers.TPESampler(
        seed=s["sampler_seed"] + done,
        multivariate=True,
        constant_liar=True,
        n_startup_trials=s["startup"],
    )


def run_static(
    overrides: Sequence[str] = (),
    *,
    force: bool = False,
    retry_errors: bool = False,
    quiet: bool = False,
    command: str = "",
    say: Callable[[str], None] | None = None,
) -> StaticReport:
    plan = plan_static(overrides, force=force, retry_errors=retry_errors)
    return execute_static(plan, quiet=quiet, command=command, say=say)


def execute_static(
    plan: StaticPlan,
    *,
    quiet: bool = False,
    command: str = "",
    say: Callable[[str], None] | None = None,
) -> StaticReport:
    import shutil

    say = say or (lambda _msg: None)
    t0 = time.perf_counter()
    ran = errors = 0
    try:
        for study in plan.studies:
            if study.replace and study.run_dir.exists():
                shutil.rmtree(study.run_dir)
                study.plan.state = "new"
            r, e = _run_study(plan, study, quiet=quiet, command=command, say=say)
            ran += r
            errors += e
    finally:
        if plan.executor is not None:
            plan.executor.close()
    return finish(plan, ran, errors, time.perf_counter() - t0, command)


def _run_study(plan: StaticPlan, study: Study, *, quiet, command, say) -> tuple[int, int]:
    import optuna

    from navtuner_cli.experiment.executors import DaskExecutor
    from navtuner_cli.experiment.ledger import Ledger
    from navtuner_cli.experiment.sweep import execute

    s = plan.settings
    study.run_dir.mkdir(parents=True, exist_ok=True)
    st = _load_study(study, s)
    ran = errors = 0
    while True:
        t_batch = time.perf_counter()
        trials = st.get_trials(deepcopy=False)
        finished = [t for t in trials if t.state.is_finished()]
        # Trials left running by a killed search come first; they keep their numbers.
        batch = [t.number for t in trials if t.state == optuna.trial.TrialState.RUNNING]
        if not batch and len(finished) >= s["trials"]:
            break
        room = max(0, min(s["batch"], s["trials"] - len(finished)) - len(batch))
        st.sampler = _sampler(s, len(trials))
        for _ in range(room):
            t = st.ask()
            for n in s["names"]:
                t.suggest_int(n, 0, len(P.BINS[n]) - 1)
            batch.append(t.number)
        by_number = {t.number: t for t in st.get_trials(deepcopy=False)}
        cells = {
            num: _trial_cells(study.plan.cells, trial_params(by_number[num].params, s["names"]))
            for num in batch
        }
        unique = {c.key: c for cs in cells.values() for c in cs}
        known = {}
        if (study.run_dir / "ledger.sqlite").is_file():
            with Ledger(study.run_dir, create=False) as led:
                known = led.outcomes(unique)
        # Recorded errors fail their trials unless the search retries them.
        redo = {"error"} if plan.retry_errors else set()
        todo = [c for k, c in unique.items() if k not in known or known[k][0] in redo]
        if todo:
            sub = dataclasses.replace(
                study.plan,
                cells=list(unique.values()),
                todo=todo,
                skipped=len(unique) - len(todo),
                executor=plan.executor,
            )
            rep = execute(sub, quiet=quiet, command=command)
            if isinstance(plan.executor, DaskExecutor):
                plan.executor = None  # execute closed its client; the next batch reconnects
            study.plan.state = "resume"
            ran += rep.ran
            errors += rep.errors
        with Ledger(study.run_dir, create=False) as led:
            known = led.outcomes(unique)
        for num in batch:
            recs = [known.get(c.key) for c in cells[num]]
            if any(r is None or r[0] != "done" for r in recs):
                st.tell(num, state=optuna.trial.TrialState.FAIL)
                continue
            obj = objective([(r[1], r[2]) for r in recs])
            # A Trial handle also reaches a trial asked by an earlier (killed) process.
            handle = optuna.trial.Trial(st, by_number[num]._trial_id)
            for k in ("sr", "spl", "successes", "episodes"):
                handle.set_user_attr(k, obj[k])
            st.tell(num, obj["value"])
        st.set_user_attr(
            "wall_time_s",
            float(st.user_attrs.get("wall_time_s", 0.0)) + time.perf_counter() - t_batch,
        )
        say(_progress_line(study, st, s))
    return ran, errors


def _best(st):
    import optuna

    done = [t for t in st.get_trials(deepcopy=False) if t.state == optuna.trial.TrialState.COMPLETE]
    if not done:
        return None
    # Highest objective; the earlier trial on an exact tie.
    return max(done, key=lambda t: (t.value, -t.number))


def _progress_line(study: Study, st, s: dict) -> str:
    import optuna

    trials = st.get_trials(deepcopy=False)
    n = sum(t.state.is_finished() for t in trials)
    failed = sum(t.state == optuna.trial.TrialState.FAIL for t in trials)
    best = _best(st)
    if best is None:
        return f"{study.name}: {n}/{s['trials']} trials, none complete ({failed} failed)"
    values = trial_params(best.params, s["names"])
    return (
        f"{study.name}: {n}/{s['trials']} trials; best so far trial {best.number}: "
        f"SR {100 * best.user_attrs['sr']:.1f} %, SPL {best.user_attrs['spl']:.3f} "
        f"({P.params_text(values)})" + (f"; {failed} failed" if failed else "")
    )


def importances(st, names: Sequence[str]) -> dict:
    """PED-ANOVA importance (optuna's default) of each searched parameter (empty when the history cannot say)."""
    import optuna

    done = [t for t in st.get_trials(deepcopy=False) if t.state == optuna.trial.TrialState.COMPLETE]
    if len(done) < 3 or len({t.value for t in done}) < 2:
        return {}
    try:
        imp = optuna.importance.get_param_importances(
            st, evaluator=optuna.importance.PedAnovaImportanceEvaluator()
        )
    except (RuntimeError, ValueError):
        return {}
    return {n: float(imp.get(n, 0.0)) for n in names}


def finish(plan: StaticPlan, ran: int, errors: int, wall: float, command: str) -> StaticReport:
    """static_best.json, static_trials.csv and the figure from every study's storage."""
    import optuna
    import pandas as pd

    s = plan.settings
    _quiet_optuna()
    entries, rows, lines = [], [], []
    for study in plan.studies:
        st = optuna.load_study(study_name=study.name, storage=study.storage)
        spec = study.plan.cells[0].spec
        for t in st.get_trials(deepcopy=False):
            values = trial_params(t.params, s["names"]) if t.params else {}
            rows.append(
                {
                    "study": study.name,
                    "trial": t.number,
                    "state": t.state.name.lower(),
                    "dv": bool(t.user_attrs.get("dv", False)),
                    **{f"param.{k}": v for k, v in values.items()},
                    "sr": t.user_attrs.get("sr"),
                    "spl": t.user_attrs.get("spl"),
                    "objective": t.value,
                }
            )
        best = _best(st)
        if best is None:
            lines.append(f"{study.name}: no complete trial; no setting written")
            continue
        values = trial_params(best.params, s["names"])
        trials = st.get_trials(deepcopy=False)
        complete = sum(t.state == optuna.trial.TrialState.COMPLETE for t in trials)
        dv = next((t for t in trials if t.user_attrs.get("dv") and t.value is not None), None)
        entry = {
            "study": study.name,
            "world": study.world,
            "layout": int(spec.world.layout),
            "placement": spec.obstacles.placement,
            "rho": float(spec.obstacles.rho),
            "per": s["per"],
            "fractions": study.fractions,
            "space": s["space"],
            "params": values,
            "objective": {k: best.user_attrs[k] for k in ("sr", "spl", "successes", "episodes")}
            | {"value": best.value},
            "best_trial": best.number,
            "trials": len(trials),
            "complete": complete,
            "failed": sum(t.state == optuna.trial.TrialState.FAIL for t in trials),
            "dv_objective": None
            if dv is None
            else {k: dv.user_attrs[k] for k in ("sr", "spl")} | {"value": dv.value},
            "seeds": s["seeds"],
            "importances": importances(st, s["names"]),
            "wall_time_s": round(float(st.user_attrs.get("wall_time_s", 0.0)), 1),
            "storage": f"{study.name}/{STORAGE_NAME}",
        }
        entries.append(entry)
        lines.append(
            f"{study.name}: best of {len(trials)} trials (trial {best.number}): "
            f"{P.params_text(values)}: SR {100 * entry['objective']['sr']:.1f} %, "
            f"SPL {entry['objective']['spl']:.3f} on {entry['objective']['episodes']} episodes"
            + (
                ""
                if dv is None
                else f" (DV: SR {100 * dv.user_attrs['sr']:.1f} %, SPL {dv.user_attrs['spl']:.3f})"
            )
            + f" [search {entry['wall_time_s']:.0f} s]"
        )
    plan.root.mkdir(parents=True, exist_ok=True)
    csv = plan.root / TRIALS_FILE
    with atomic.atomic_write(csv, newline="") as fh:
        pd.DataFrame(rows).to_csv(fh, index=False)
    best_path = plan.root / static_best.FILENAME
    figure = None
    if entries:
        table = {
            "format": static_best.FORMAT,
            "name": plan.name,
            "space": s["space"],
            "per": s["per"],
            "updated": datetime.now(UTC).isoformat(timespec="seconds"),
            "command": command,
            "entries": entries,
        }
        static_best.write(best_path, table)
        lines.append(f"static settings -> {best_path}")
        figure = _figure(plan.root, table, pd.read_csv(csv))
    lines.insert(
        0, f"static search {plan.name}: {ran} episodes run, {errors} errors [{wall:.1f} s]"
    )
    return StaticReport(
        root=plan.root,
        best=best_path,
        trials_csv=csv,
        figure=figure,
        entries=entries,
        ran=ran,
        errors=errors,
        wall_time=wall,
        lines=lines,
    )


def _figure(root: Path, table: dict, trials) -> Path:
    from analysis import figures
    from analysis.static import search_figure

    fig = search_figure(table, trials)
    (path,) = figures.save(fig, root / FIGURE_STEM, formats=("png",))
    return path
