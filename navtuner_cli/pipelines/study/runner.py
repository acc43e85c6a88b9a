"""Running the study: each unit calls the job its sub-command calls, then records
its wall time in reproduce.json.
"""

from __future__ import annotations

import datetime as _dt
import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

from navtuner_cli import atomic
from navtuner_cli.errors import NavTunerError
from navtuner_cli.pipelines.study.rates import local_jobs
from navtuner_cli.pipelines.study.state import check_resumable, read_state, write_state
from navtuner_cli.pipelines.study.units import STATE_VERSION, Study, Unit


@dataclass
class UnitResult:
    name: str
    skipped: bool
    wall_s: float
    summary: str


def run(
    study: Study,
    *,
    quiet: bool = False,
    say: Callable[[str], None] = print,
    command: str = "",
    archive: Path | None = None,
) -> list[UnitResult]:
    """Run every unit not yet recorded as done, in stage order; then the report.
    With `archive`, a study folder not begun yet is first filled from it, and every
    finished unit's small outputs are copied there (`pipelines.study.archive`)."""
    from navtuner_cli.pipelines.shipping import head_commit
    from navtuner_cli.pipelines.study import archive as kept

    if archive is not None and read_state(study.out) is None:
        copied = kept.restore(study.out, archive)
        if copied:
            say(f"{study.out}: {copied} files restored from the archive {archive}")
    state = check_resumable(study)
    if state is not None and state.get("id"):
        study.id = state["id"]  # planned before the restore: the archived study's id
    study.out.mkdir(parents=True, exist_ok=True)
    if state is None:
        state = {
            "version": STATE_VERSION,
            "scale": study.scale,
            "overrides": study.overrides,
            "tuners": study.evaluation["tuners"],
            "created": _now(),
            "units": {},
            "id": study.id,
        }
        write_state(study.out, state)
    elif not state.get("id") and study.id:  # a study begun before studies had ids
        state["id"] = study.id
        write_state(study.out, state)
    _copy_inputs(study)
    if archive is not None:  # units finished before the archive was named, or since it was written
        have = (read_state(archive) or {}).get("units", {})
        for unit in study.units:
            if state["units"].get(unit.name, {}).get("done") and not have.get(unit.name, {}).get("done"):
                kept.save(study, unit, archive)
    note = None if quiet else _once(say)
    results: list[UnitResult] = []
    ran_any = False
    n = len(study.units)
    commit = head_commit()
    for i, unit in enumerate(study.units, start=1):
        head = f"[{i}/{n}] {unit.name}"
        done = state["units"].get(unit.name, {})
        if done.get("done") and _inputs_gone(study, unit, state):
            say(f"{head}: done before, but what a later unit reads from it is gone: run again")
            done = {}
        redraw = unit.stage == "report" and (ran_any or not (study.out / "report" / "index.md").is_file())
        if done.get("done") and not redraw:
            say(f"{head}: done before ({done.get('wall_s', 0):.0f} s), skipped")
            results.append(UnitResult(unit.name, True, 0.0, "skipped"))
            continue
        say(f"{head}: {_describe(unit)}")
        t0 = time.perf_counter()
        summary, measured = _RUNNERS[unit.stage](study, unit, quiet, command, note)
        wall = time.perf_counter() - t0
        state["units"][unit.name] = {
            "done": True,
            "wall_s": round(wall, 2),
            "finished": _now(),
            "measured": measured,
            "commit": commit,
        }
        state["updated"] = _now()
        write_state(study.out, state)
        if archive is not None:
            kept.save(study, unit, archive)
        ran_any = True
        say(f"{head}: {summary} [{wall:.0f} s]")
        results.append(UnitResult(unit.name, False, wall, summary))
    return results


def _inputs_gone(study: Study, unit: Unit, state: dict) -> bool:
    """A finished collection whose samples are gone (a study restored from its archive,
    which keeps no samples) while a supervised training still needs them."""
    from navtuner_cli.runfolder import DATASET_FILE

    if unit.stage != "collect" or (study.out / unit.info["name"] / DATASET_FILE).is_file():
        return False
    units = state.get("units", {})
    return any(u.stage == "supervised" and not units.get(u.name, {}).get("done")
               for u in study.units)  # fmt: skip


def _once(say: Callable[[str], None]) -> Callable[[str], None]:
    """`say`, each line once: a tuner's file is named once for the whole study."""
    seen: set[str] = set()

    def note(line: str) -> None:
        if line not in seen:
            seen.add(line)
            say(line)

    return note


def _copy_inputs(study: Study) -> None:
    """Copy the files of tuners the study does not make into it, once (atomically)."""
    import shutil

    for rel, src in study.inputs.items():
        dest = study.out / rel
        if dest.is_file():
            continue
        dest.parent.mkdir(parents=True, exist_ok=True)
        with atomic.atomic_path(dest) as tmp:
            shutil.copyfile(src, tmp)


def _describe(unit: Unit) -> str:
    if unit.stage == "collect":
        return f"{unit.episodes} collection episodes"
    if unit.stage == "supervised":
        return "training on the collection's samples"
    if unit.stage == "dqn":
        return f"{unit.rollouts} training rollouts, then {unit.episodes} greedy-evaluation episodes"
    if unit.stage == "baselines" and unit.info["kind"] == "static":
        return (f"static search, {unit.info['space']}: {unit.info['trials']} trials x "
                f"{len(unit.info['seeds'])} seeds (at most {unit.episodes} episodes)")
    if unit.stage == "baselines":
        return f"the dominant setting of {unit.info['preset']}'s greedy policy as {unit.info['mode']}"
    if unit.stage == "evaluate":
        return f"{unit.episodes} evaluation episodes"
    return "drawing the report"


def _measure(key: str, amount: float, wall: float, workers: int | None = 1) -> dict:
    """A rate measurement: `amount` units in `wall` seconds on `workers` parallel workers;
    cpu_s = wall x workers, the seconds one worker would take (None on a cluster of
    unknown size: such a measurement sets no rate)."""
    cpu = None if workers is None else round(wall * workers, 3)
    return {
        "key": key,
        "amount": amount,
        "wall_s": round(wall, 3),
        "workers": workers,
        "cpu_s": cpu,
    }


def _run_collect(study: Study, unit: Unit, quiet: bool, command: str, note=None):
    from navtuner_cli.pipelines.collection import execute_collect, plan_collect

    t0 = time.perf_counter()
    p = plan_collect(study.stage_overrides(unit), retry_errors=True)
    todo = sum(len(sw.todo) for _, sw in p.sweeps)
    rep = execute_collect(p, quiet=quiet, command=command)
    wall = time.perf_counter() - t0
    c = unit.costs[0]
    measured = [_measure(c.key, todo, wall, local_jobs(study))] if todo else []
    _check_errors(rep.errors, unit, rep.run_dir)
    return rep.summary(), measured


def _run_supervised(study: Study, unit: Unit, quiet: bool, command: str, note=None):
    from navtuner_cli.pipelines.supervised_training import plan_training, run_job

    t0 = time.perf_counter()
    (job,) = plan_training(study.stage_overrides(unit))
    res = run_job(job, quiet=quiet)
    wall = time.perf_counter() - t0
    c = unit.costs[0]
    # The rate is per epoch run: a training stopped early ran fewer than the planned
    # (and projected) epochs, and its time says nothing about the ones it skipped.
    amount = c.amount * res.epochs_run / res.epochs
    return res.line, [_measure(c.key, amount, wall)]


def _run_dqn(study: Study, unit: Unit, quiet: bool, command: str, note=None):
    from navtuner_cli.pipelines.dqn_training import prepare, train_with_progress
    from navtuner_cli.pipelines.greedy_evaluation import evaluate

    setup = prepare(study.stage_overrides(unit), note=note)
    t0 = time.perf_counter()
    result = train_with_progress(setup, quiet=quiet)
    t1 = time.perf_counter()
    measured = []
    todo = result.rollouts - (result.resumed_from or 0)
    if todo > 0:
        measured.append(_measure(unit.costs[0].key, todo, t1 - t0))
    parts = [f"{result.rollouts} rollouts, SR (last 50) {result.sr_window:.2f}"]
    if setup.spec.tuner.dqn.eval_every > 0:
        ev = evaluate(setup, quiet=quiet)
        if ev.episodes_run:
            measured.append(_measure(unit.costs[1].key, ev.episodes_run, time.perf_counter() - t1,
                                     local_jobs(study)))  # fmt: skip
        curve = " ".join(f"{float(r['sr']):.0%}" for r in ev.rows if r["sr"])
        parts.append(f"greedy SR per snapshot {curve}")
    return "; ".join(parts), measured


def _run_baselines(study: Study, unit: Unit, quiet: bool, command: str, note=None):
    if unit.info["kind"] == "static":
        return _run_static(study, unit, quiet, command)
    from navtuner_cli import params as P
    from navtuner_cli.pipelines.mode_preset import derive, write

    t0 = time.perf_counter()
    preset = derive(study.out / unit.info["train"], unit.info["mode"])
    (study.conf_dir / "tuner").mkdir(parents=True, exist_ok=True)
    write(preset, study.conf_dir / "tuner" / f"{preset.name}.yaml")
    top = preset.modes[0]
    values = P.params_text(preset.params)
    line = (f"{preset.name}: {values} (held {100 * top.share:.1f} % of the time over "
            f"{preset.episodes} greedy episodes)")  # fmt: skip
    return line, [_measure(unit.costs[0].key, 1, time.perf_counter() - t0)]


def _run_static(study: Study, unit: Unit, quiet: bool, command: str):
    """A static search on the training distribution, its best setting written as the
    fixed preset <study>/conf/tuner/<name>.yaml (held everywhere the study evaluates)."""
    from navtuner_cli import params as P
    from navtuner_cli.pipelines.mode_preset import fixed_preset_text
    from navtuner_cli.pipelines.static_search import run_static
    from navtuner_cli.policy import static_best

    t0 = time.perf_counter()
    rep = run_static(study.stage_overrides(unit), retry_errors=True, quiet=quiet, command=command)
    wall = time.perf_counter() - t0
    _check_errors(rep.errors, unit, rep.root)
    (entry,) = static_best.read(rep.best)["entries"]  # one cell: the training condition
    name, info = unit.info["name"], unit.info
    seeds = info["seeds"]
    text = fixed_preset_text(name, [
        f"{name}: the best fixed {info['space']} setting of a static search (optuna TPE,",
        f"{info['trials']} trials, DV first) on the training distribution",
        f"({static_best.condition_text(entry)}), seeds {seeds[0]}-{seeds[-1]}:",
        f"SR {entry['objective'].get('sr', float('nan')):.3f} there, held here for the whole episode.",
        f"Written by the study from {rep.best.relative_to(study.out)}.",
    ], entry["params"])  # fmt: skip
    (study.conf_dir / "tuner").mkdir(parents=True, exist_ok=True)
    atomic.write_text(study.conf_dir / "tuner" / f"{name}.yaml", text)
    line = (f"{name}: {P.params_text(entry['params'])} (SR {entry['objective'].get('sr', 0):.1%} "
            f"on {len(seeds)} search seeds; {rep.ran} episodes run)")  # fmt: skip
    measured = [_measure(unit.costs[0].key, rep.ran, wall, local_jobs(study))] if rep.ran else []
    return line, measured


def _run_evaluate(study: Study, unit: Unit, quiet: bool, command: str, note=None):
    from navtuner_cli.experiment.sweep import execute, plan_sweep

    t0 = time.perf_counter()
    p = plan_sweep(study.stage_overrides(unit), retry_errors=True, note=note)
    todo = len(p.todo)
    rep = execute(p, quiet=quiet, command=command)
    wall = time.perf_counter() - t0
    c = unit.costs[0]
    measured = [_measure(c.key, todo, wall, local_jobs(study))] if todo else []
    _check_errors(rep.errors, unit, rep.run_dir)
    return rep.summary(), measured


def _check_errors(errors: int, unit: Unit, where) -> None:
    """A unit with episodes that raised is not finished: the rerun runs them again
    (the plans above retry errors), the finished episodes are kept."""
    if errors:
        raise NavTunerError(
            f"{errors} episodes of {unit.name} raised (tracebacks in the sweep.log files under {where}); "
            "fix the cause and rerun: finished episodes are kept, the failed ones run again"
        )


def _run_report(study: Study, unit: Unit, quiet: bool, command: str, note=None):
    from navtuner_cli.pipelines.reporting import write_report

    t0 = time.perf_counter()
    rep, dest = write_report([study.out], study.out / "report", ("png",), quiet=quiet)
    figs = sum(1 for item in rep.items if item.figure)
    line = f"{dest / 'index.md'}: {rep.episodes} episodes, {figs} figures" + (
        f"; not drawn: {'; '.join(rep.notes)}" if rep.notes else ""
    )
    return line, [_measure("report", 1, time.perf_counter() - t0)]


_RUNNERS = {
    "collect": _run_collect,
    "supervised": _run_supervised,
    "dqn": _run_dqn,
    "baselines": _run_baselines,
    "evaluate": _run_evaluate,
    "report": _run_report,
}


def _now() -> str:
    return _dt.datetime.now().isoformat(timespec="seconds")




def format_plan(proj: dict, study: Study) -> str:
    """The plan as text: stages, evaluation grid, projection."""

    from navtuner_cli.pipelines.planning import hms

    lines = [
        f"navtuner reproduce --scale {study.scale}: {study.description}",
        f"  into {study.out}",
    ]
    for st in proj["stages"]:
        bits = [f"{st['units']} unit{'s' if st['units'] != 1 else ''}"]
        if st["episodes"]:
            bits.append(f"{st['episodes']} episodes")
        if st["rollouts"]:
            bits.append(f"{st['rollouts']} rollouts")
        lines.append(f"  {st['name']:<10} {', '.join(bits):<42} ~{hms(st['projected_s'])}")
    ev = proj["evaluation"]
    seeds = ", ".join(f"{k} {v}" for k, v in ev["seeds"].items())
    lines += [
        f"  evaluation: {len(ev['tuners'])} tuners x {len(ev['levels'])} levels "
        f"{[round(x, 2) for x in ev['levels']]}; paired seeds per cell: {seeds} "
        f"(from {study.evaluation['seed_start']})",
        f"  tuners: {', '.join(ev['tuners'])}",
        f"  projected: {hms(proj['projected_s'])} here ({proj['local_workers']} local workers); "
        + ", ".join(
            f"{n} dask workers {hms(s)}" for n, s in proj["projected_s_per_workers"].items()
        ),
    ]
    refs = sorted({v["source"] for v in proj["rates"].values()})
    lines.append("  rates from: " + "; ".join(refs))
    return "\n".join(lines)
