"""The whole study, staged and resumable: `navtuner reproduce --scale smoke|quick|paper`.

A scale (conf/reproduce/<scale>.yaml) lists what each stage does; every stage
calls the functions its sub-command calls, with `paths.runs_dir` set to the
study's folder, so the study is self-contained and its tuners find only its
own models and best values:

    <out>/<collect.name>/...              1. collect: ledgers, dataset.npz, best_values.json
    <out>/<collect.name>/models/<preset>  2. the six supervised tuners
    <out>/train_<preset>/...              3. DQN trainings and their greedy curves
    <out>/eval_<scene>/...                4. one evaluation sweep per scene (all tuners, same seeds)
    <out>/report/                         5. navtuner report over the whole folder
    <out>/reproduce.json                  the study's state: scale, finished units, their wall times

A unit (one collection, one training, one scene's sweep) is recorded in
reproduce.json when it finishes; a rerun skips it. An interrupted unit resumes
from its own checkpoints (ledgers, DQN checkpoints). The wall times recorded
there are this machine's rates, from which `--plan` projects any scale.
"""

from __future__ import annotations

import dataclasses
import datetime as _dt
import json
import math
import os
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path

from navtuner_cli.errors import NavTunerError

SCALES = ("smoke", "quick", "paper")
STAGES = ("collect", "supervised", "dqn", "evaluate", "report")
STATE_FILE = "reproduce.json"
RATES_FILE = "rates.yaml"  # conf/reproduce/rates.yaml: reference rates, when nothing is measured
WORKERS = (4, 8, 16, 32)  # the cluster sizes --plan projects by default
SUPERVISED_PRESETS = (
    "classifier_linear", "classifier_mlp", "classifier_cnn",
    "regressor_linear", "regressor_mlp", "regressor_cnn",
)  # fmt: skip
STATE_VERSION = 1
# Tuner kinds whose files (best values) the study itself makes whatever the preset;
# the learned kinds' files it makes only for the presets it trains.
_MADE_HERE = ("fixed", "oracle")
_LEARNED = ("classifier", "regressor", "dqn")
# What the stages set themselves: a shared override of these would change what one
# stage means (the collection's grid, the evaluation's scenes, levels and seeds).
_OWNED_PREFIXES = ("tuner", "sweep", "collect", "world", "seed")
_OWNED_KEYS = (
    "obstacles.rho", "obstacles.count", "obstacles.fraction", "obstacles.placement",
    "obstacles.types",
)  # fmt: skip


# --------------------------------------------------------------------------- plan


@dataclass(frozen=True)
class Cost:
    """`amount` units at the seconds-per-unit rate `key`; `parallel` costs are episodes
    spread over the executor's workers (they shrink with more workers)."""

    key: str
    amount: float
    parallel: bool


@dataclass
class Unit:
    stage: str
    name: str  # unique, e.g. "dqn/dqn_7d", "evaluate/maze"
    overrides: list[str]  # the stage's own overrides (the study's are added when run)
    episodes: int = 0
    rollouts: int = 0
    costs: list[Cost] = field(default_factory=list)
    info: dict = field(default_factory=dict)  # what the stage needs besides overrides


@dataclass
class Study:
    scale: str
    out: Path
    overrides: list[str]  # the user's, passed to every stage (executor=..., seed=...)
    units: list[Unit]
    evaluation: dict
    description: str = ""
    inputs: dict = field(default_factory=dict)  # files copied in: path in the study -> source

    def stage_overrides(self, unit: Unit) -> list[str]:
        # The study's folder after the user's overrides: a paths.runs_dir given there
        # places the default --out and the measured rates, never a stage's files.
        return [*self.overrides, f"paths.runs_dir={self.out}", *unit.overrides]


def scale_path(scale: str) -> Path:
    from navtuner_cli.config import conf_dir

    if scale not in SCALES:
        raise NavTunerError(f"unknown scale {scale!r}; use {', '.join(SCALES)}")
    return conf_dir() / "reproduce" / f"{scale}.yaml"


def _load_yaml(path: Path) -> dict:
    from omegaconf import OmegaConf

    try:
        data = OmegaConf.to_container(OmegaConf.load(path), resolve=True)
    except Exception as exc:  # a damaged scale file: one line
        raise NavTunerError(f"cannot read {path}: {str(exc).strip().splitlines()[0]}") from None
    if not isinstance(data, dict):
        raise NavTunerError(f"{path} is not a mapping")
    return data


def _strs(value, where: str) -> list[str]:
    if value is None:
        return []
    if not isinstance(value, list) or not all(isinstance(v, str) for v in value):
        raise NavTunerError(f"{where} must be a list of overrides (strings)")
    return list(value)


def _int(value, where: str, lo: int = 0) -> int:
    if isinstance(value, bool) or not isinstance(value, int) or value < lo:
        raise NavTunerError(f"{where} must be an integer >= {lo}, got {value!r}")
    return value


def plan(
    scale: str,
    out: Path | str | None = None,
    overrides: Sequence[str] = (),
    extra_tuners: Sequence[str] = (),
) -> Study:
    """Read the scale, compose and check every stage's config; writes nothing."""
    from navtuner_cli.config import compose, owned_override, runs_dir, to_object
    from navtuner_cli.learn.collect import collect_settings
    from navtuner_cli.tuners.registry import check_spec

    path = scale_path(scale)
    data = _load_yaml(path)
    where = f"{path.name}:"
    overrides = list(overrides)
    key = owned_override(overrides, _OWNED_PREFIXES, _OWNED_KEYS)
    if key is not None:
        raise NavTunerError(
            f"reproduce sets {key} itself per stage (the scale's config); pass only "
            "settings every stage shares, such as executor=dask or executor.n_jobs=4"
        )
    base = compose(overrides)  # the user's overrides alone: a bad one fails here, once
    if out is None:
        out = runs_dir(base) / f"reproduce_{scale}"
    out = Path(os.path.abspath(os.path.expanduser(str(out))))
    _check_folder(out, scale, overrides)  # before the slower composing below
    units: list[Unit] = []

    # 1. collect
    col = _strs(data.get("collect"), f"{where} collect")
    cfg = compose([*overrides, *col])
    s = collect_settings(cfg)
    n_col = len(s["rhos"]) * int(s["runs"]) * sum(len(s["bins"][p]) for p in s["parameters"])
    col_timeout = s["timeout"] if s["timeout"] is not None else float(cfg.episode.timeout)
    collect_sel = [o for o in col if o.split("=", 1)[0].lstrip("+~").split(".")[0] == "collect"]
    units.append(Unit("collect", "collect", col, episodes=n_col,
                      costs=[Cost(f"collect@{col_timeout:g}", n_col, True)],
                      info={"name": s["name"], "runs": int(s["runs"])}))  # fmt: skip

    # 2. supervised: the six presets on the collection's samples
    sup = _strs(data.get("supervised"), f"{where} supervised")
    checked: set[str] = set()  # tuner presets composed and checked already
    inputs: dict[str, str] = {}  # files the study copies in: path in the study -> source
    for preset in SUPERVISED_PRESETS:
        ovs = [*collect_sel, *sup, f"tuner={preset}"]
        t = to_object(compose([*overrides, *ovs])).tuner
        check_spec(t)
        checked.add(preset)
        units.append(Unit("supervised", f"supervised/{preset}", ovs,
                          costs=[Cost(f"supervised:{t.arch}", t.supervised.epochs * n_col, False)],
                          info={"preset": preset, "collect": s["name"]}))  # fmt: skip

    # 3. DQN presets
    dqn = data.get("dqn") or {}
    if not isinstance(dqn, dict) or not dqn:
        raise NavTunerError(f"{where} dqn must map DQN presets to their overrides")
    refs: set = set()
    for preset, ovs in dqn.items():
        ovs = [*_strs(ovs, f"{where} dqn.{preset}"), f"tuner={preset}"]
        t = to_object(compose([*overrides, *ovs])).tuner
        check_spec(t)
        checked.add(preset)
        if t.kind != "dqn":
            raise NavTunerError(f"{where} dqn.{preset} is of kind {t.kind!r}, not dqn")
        d = t.dqn
        snaps = d.rollouts // d.eval_every + 1 if d.eval_every > 0 else 0
        greedy = snaps * d.eval_episodes
        ref = (d.eval_episodes, d.eval_seed_start, d.episode_timeout)
        if snaps and ref not in refs:  # DV and the 2x2 fixed grid, shared by equal settings
            refs.add(ref)
            greedy += 4 * d.eval_episodes
        units.append(Unit("dqn", f"dqn/{preset}", ovs, episodes=greedy, rollouts=d.rollouts,
                          costs=[Cost(f"dqn:{t.space}@{d.episode_timeout:g}", d.rollouts, False),
                                 Cost(f"greedy@{d.episode_timeout:g}", greedy, True)],
                          info={"preset": preset, "greedy_seeds": (d.eval_seed_start, d.eval_episodes)}))  # fmt: skip

    # 4. evaluation: one sweep per scene, every tuner on the same seeds
    ev = data.get("evaluation") or {}
    ev_ovs = _strs(ev.get("overrides"), f"{where} evaluation.overrides")
    levels = ev.get("levels")
    if not isinstance(levels, list) or not levels:
        raise NavTunerError(f"{where} evaluation.levels must be a list of obstacle fractions")
    tuners = list(dict.fromkeys([*_strs(ev.get("tuners"), f"{where} evaluation.tuners"),
                                 *extra_tuners]))  # fmt: skip
    if not tuners:
        raise NavTunerError(f"{where} evaluation.tuners is empty")
    seed_start = _int(ev.get("seed_start"), f"{where} evaluation.seed_start")
    scenes = ev.get("scenes")
    if not isinstance(scenes, dict) or not scenes:
        raise NavTunerError(f"{where} evaluation.scenes must map scene names to their worlds")
    from navtuner_cli.experiment.grid import format_value

    axes = format_value({"obstacles.fraction": [float(x) for x in levels], "tuner": tuners})
    trained = set(checked)  # the supervised and DQN presets of stages 2 and 3
    seeds_of: dict[str, int] = {}
    for scene, sc in scenes.items():
        if not isinstance(sc, dict):
            raise NavTunerError(f"{where} evaluation.scenes.{scene} must hold overrides and seeds")
        n = _int(sc.get("seeds"), f"{where} evaluation.scenes.{scene}.seeds", 1)
        seeds_of[scene] = n
        ovs = [*ev_ovs, *_strs(sc.get("overrides"), f"{where} evaluation.scenes.{scene}.overrides"),
               f"sweep.name=eval_{scene}", f"sweep.axes={axes}", f"sweep.seeds={n}",
               f"sweep.seed_start={seed_start}"]  # fmt: skip
        c = compose([*overrides, *ovs])
        for tname in tuners:  # every other tuner preset exists and is well formed (once)
            if tname not in checked:
                t = check_spec(to_object(compose([*overrides, *ovs, f"tuner={tname}"])).tuner)
                if t.kind in _LEARNED:
                    raise NavTunerError(
                        f"tuner {tname} ({t.kind}) is not one the study trains: reproduce "
                        f"evaluates its own {t.kind} tuners ({', '.join(sorted(trained))}); "
                        "--tuner adds presets of other kinds, such as static"
                    )
                if t.kind not in _MADE_HERE:  # the study copies in the file it reads
                    inputs.update(_tuner_inputs(t, tname, runs_dir(base)))
                checked.add(tname)
        n_ep = n * len(levels) * len(tuners)
        units.append(Unit("evaluate", f"evaluate/{scene}", ovs, episodes=n_ep,
                          costs=[Cost(f"evaluate:{c.world.name}@{c.episode.timeout:g}", n_ep, True)],
                          info={"scene": scene, "world": str(c.world.name)}))  # fmt: skip
    _check_seed_ranges(seed_start, max(seeds_of.values()), s, units, base)

    # 5. report
    units.append(Unit("report", "report", [], costs=[Cost("report", 1, False)]))
    evaluation = {
        "scenes": list(scenes),
        "levels": [float(x) for x in levels],
        "tuners": tuners,
        "seeds": seeds_of,
        "seed_start": seed_start,
    }
    return Study(scale, out, overrides, units, evaluation, str(data.get("description", "")), inputs)


def _tuner_inputs(spec, name: str, runs: Path) -> dict[str, str]:
    """The file a tuner the study does not make reads (a static tuner's
    static_best.json): the newest under the user's runs folder, or the configured
    one, copied into <study>/inputs/<name>/ so the study keeps what it evaluated."""
    from navtuner_cli.tuners.lookup import resolve

    got = resolve(spec, runs)
    files = {}
    for attr in ("model", "best_values"):
        path = getattr(got, attr, "")
        if path:
            files[f"inputs/{name}/{Path(path).name}"] = str(Path(path).resolve())
    return files


def _check_seed_ranges(start: int, n: int, collect: dict, units: list[Unit], base) -> None:
    """Evaluation seeds overlap no seed of the collection, the greedy evaluations, the
    DQN training rollouts or a static search (static.seed_start, static.seeds)."""
    from navtuner_cli.learn.train_dqn import TRAIN_SEED_BASE

    used = [
        ("collection", int(collect["seed_start"]), int(collect["runs"])),
        ("DQN training", TRAIN_SEED_BASE, TRAIN_SEED_BASE),
    ]
    seeds = base.static.seeds
    if isinstance(seeds, int):  # a count from static.seed_start, or a list of seeds
        used.append(("static search", int(base.static.seed_start), seeds))
    else:
        used += [("static search", int(x), 1) for x in seeds]
    for u in units:
        if u.stage == "dqn":
            used.append((f"{u.name} greedy evaluation", *u.info["greedy_seeds"]))
    for what, lo, count in used:
        if lo < start + n and start < lo + count:
            raise NavTunerError(
                f"evaluation seeds {start}-{start + n - 1} overlap the {what} seeds "
                f"{lo}-{lo + count - 1}: move evaluation.seed_start"
            )


# --------------------------------------------------------------------------- state


def read_state(out: Path) -> dict | None:
    path = Path(out) / STATE_FILE
    if not path.is_file():
        return None
    try:
        state = json.loads(path.read_text())
        if not isinstance(state, dict) or not isinstance(state.get("units"), dict):
            raise ValueError("not a study state")
    except (OSError, ValueError) as exc:
        raise NavTunerError(f"{path} is damaged ({exc}); move it away to start over") from None
    return state


def _write_state(out: Path, state: dict) -> None:
    path = out / STATE_FILE
    tmp = path.with_name(f".{path.name}.{os.getpid()}.tmp")
    tmp.write_text(json.dumps(state, indent=1, sort_keys=True) + "\n")
    os.replace(tmp, path)


# What a unit reads from earlier stages: a DQN unit the collection's best values
# (warm start), an evaluation every trained model, the report every evaluation.
NEEDS = {
    "collect": (),
    "supervised": ("collect",),
    "dqn": ("collect",),
    "evaluate": ("collect", "supervised", "dqn"),
    "report": ("evaluate",),
}


def select(study: Study, only: Sequence[str], state: dict | None = None) -> Study:
    """The study with only the units `only` names (unit names such as dqn/dqn_7d, or
    stage names such as dqn); refused when a named unit needs an earlier stage's unit
    that is neither done (in `state`) nor named too."""
    if not only:
        return study
    names = [u.name for u in study.units]
    wanted: list[str] = []
    for item in only:
        hit = [u.name for u in study.units if item in (u.name, u.stage)]
        if not hit:
            raise NavTunerError(
                f"--only {item}: no such unit or stage in the {study.scale} study; "
                f"units: {', '.join(names)}"
            )
        wanted += [h for h in hit if h not in wanted]
    done = {k for k, v in ((state or {}).get("units") or {}).items() if v.get("done")}
    keep = [u for u in study.units if u.name in wanted]
    for u in keep:
        missing = [
            v.name for v in study.units
            if v.stage in NEEDS[u.stage] and v.name not in done and v.name not in wanted
        ]  # fmt: skip
        if missing:
            raise NavTunerError(
                f"--only {u.name} needs {', '.join(missing)} of the study, not done yet: "
                "name it too, or run it first"
            )
    return dataclasses.replace(study, units=keep)


def check_resumable(study: Study) -> dict | None:
    """The existing state of `study.out`, refused when it holds another study: another
    scale, other overrides or another set of evaluated tuners (--tuner)."""
    state = _check_folder(study.out, study.scale, study.overrides)
    tuners = study.evaluation["tuners"]
    if state is not None and state.get("tuners", tuners) != tuners:
        raise NavTunerError(
            f"{study.out} evaluates the tuners {state['tuners']}, now {tuners}: "
            "use the same --tuner options or another --out"
        )
    return state


def _check_folder(out: Path, scale: str, overrides: list[str]) -> dict | None:
    state = read_state(out)
    if state is None:
        if out.exists() and (not out.is_dir() or any(out.iterdir())):
            raise NavTunerError(
                f"{out} exists and holds no {STATE_FILE}: not a study folder; use another --out"
            )
        return None
    if state.get("scale") != scale:
        raise NavTunerError(
            f"{out} holds a {state.get('scale')} study, not {scale}: use another --out"
        )
    if state.get("overrides", []) != overrides:
        raise NavTunerError(
            f"{out} was run with overrides {state.get('overrides')}, now {overrides}: "
            "use the same overrides or another --out"
        )
    return state


# --------------------------------------------------------------------------- rates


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
    from navtuner_cli.config import conf_dir

    ref = _load_yaml(conf_dir() / "reproduce" / RATES_FILE)
    table = {
        str(k): {"rate": float(v), "amount": 0.0, "source": "reference"}
        for k, v in (ref.get("rates") or {}).items()
    }
    table.update(_measured_rates(runs))
    return table


def _rate_of(key: str, table: dict[str, dict]) -> tuple[float, str]:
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
    local = _local_jobs(study) or 1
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
                r, src = _rate_of(c.key, table)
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


def _local_jobs(study: Study) -> int | None:
    """The local executor's worker processes (n_jobs 0: all cores); None on a dask cluster,
    whose size this process does not know."""
    from navtuner_cli.config import compose

    cfg = compose(study.overrides)
    if cfg.executor.kind != "local":
        return None
    return int(cfg.executor.n_jobs) or (os.cpu_count() or 1)


# --------------------------------------------------------------------------- running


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
) -> list[UnitResult]:
    """Run every unit not yet recorded as done, in stage order; then the report."""
    state = check_resumable(study)
    study.out.mkdir(parents=True, exist_ok=True)
    if state is None:
        state = {
            "version": STATE_VERSION,
            "scale": study.scale,
            "overrides": study.overrides,
            "tuners": study.evaluation["tuners"],
            "created": _now(),
            "units": {},
        }
        _write_state(study.out, state)
    _copy_inputs(study)
    results: list[UnitResult] = []
    ran_any = False
    n = len(study.units)
    for i, unit in enumerate(study.units, start=1):
        head = f"[{i}/{n}] {unit.name}"
        done = state["units"].get(unit.name, {})
        if done.get("done") and not (unit.stage == "report" and ran_any):
            say(f"{head}: done before ({done.get('wall_s', 0):.0f} s), skipped")
            results.append(UnitResult(unit.name, True, 0.0, "skipped"))
            continue
        say(f"{head}: {_describe(unit)}")
        t0 = time.perf_counter()
        summary, measured = _RUNNERS[unit.stage](study, unit, quiet, command)
        wall = time.perf_counter() - t0
        state["units"][unit.name] = {
            "done": True,
            "wall_s": round(wall, 2),
            "finished": _now(),
            "measured": measured,
        }
        state["updated"] = _now()
        _write_state(study.out, state)
        ran_any = True
        say(f"{head}: {summary} [{wall:.0f} s]")
        results.append(UnitResult(unit.name, False, wall, summary))
    return results


def _copy_inputs(study: Study) -> None:
    """Copy the files of tuners the study does not make into it, once (atomically)."""
    import shutil

    for rel, src in study.inputs.items():
        dest = study.out / rel
        if dest.is_file():
            continue
        dest.parent.mkdir(parents=True, exist_ok=True)
        tmp = dest.with_name(f".{dest.name}.{os.getpid()}.tmp")
        shutil.copyfile(src, tmp)
        os.replace(tmp, dest)


def _describe(unit: Unit) -> str:
    if unit.stage == "collect":
        return f"{unit.episodes} collection episodes"
    if unit.stage == "supervised":
        return "training on the collection's samples"
    if unit.stage == "dqn":
        return f"{unit.rollouts} training rollouts, then {unit.episodes} greedy-evaluation episodes"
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


def _run_collect(study: Study, unit: Unit, quiet: bool, command: str):
    from navtuner_cli.learn.collect import execute_collect, plan_collect

    t0 = time.perf_counter()
    p = plan_collect(study.stage_overrides(unit), retry_errors=True)
    todo = sum(len(sw.todo) for _, sw in p.sweeps)
    rep = execute_collect(p, quiet=quiet, command=command)
    wall = time.perf_counter() - t0
    c = unit.costs[0]
    measured = [_measure(c.key, todo, wall, _local_jobs(study))] if todo else []
    _check_errors(rep.errors, unit, rep.run_dir)
    return rep.summary(), measured


def _run_supervised(study: Study, unit: Unit, quiet: bool, command: str):
    from navtuner_cli.commands.train_supervised import plan_training, train_job

    t0 = time.perf_counter()
    (job,) = plan_training(study.stage_overrides(unit))
    line = train_job(job, quiet=quiet)
    wall = time.perf_counter() - t0
    c = unit.costs[0]
    return line, [_measure(c.key, c.amount, wall)]


def _run_dqn(study: Study, unit: Unit, quiet: bool, command: str):
    from navtuner_cli.commands.train_dqn import _progress
    from navtuner_cli.learn.greedy_eval import evaluate
    from navtuner_cli.learn.train_dqn import prepare, train

    setup = prepare(study.stage_overrides(unit))
    progress, task = _progress(quiet, setup.spec.tuner.name, setup.spec.tuner.dqn.rollouts)

    def on_rollout(row: dict, summary: dict) -> None:
        if progress is not None:
            progress.update(
                task, completed=int(row["rollout"]), sr=row["sr_window"], eps=row["epsilon"]
            )

    t0 = time.perf_counter()
    try:
        result = train(setup, on_rollout=on_rollout)
    finally:
        if progress is not None:
            progress.stop()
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
                                     _local_jobs(study)))  # fmt: skip
        curve = " ".join(f"{float(r['sr']):.0%}" for r in ev.rows if r["sr"])
        parts.append(f"greedy SR per snapshot {curve}")
    return "; ".join(parts), measured


def _run_evaluate(study: Study, unit: Unit, quiet: bool, command: str):
    from navtuner_cli.experiment.sweep import execute, plan_sweep

    t0 = time.perf_counter()
    p = plan_sweep(study.stage_overrides(unit), retry_errors=True)
    todo = len(p.todo)
    rep = execute(p, quiet=quiet, command=command)
    wall = time.perf_counter() - t0
    c = unit.costs[0]
    measured = [_measure(c.key, todo, wall, _local_jobs(study))] if todo else []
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


def _run_report(study: Study, unit: Unit, quiet: bool, command: str):
    from navtuner_cli.commands.report import write_report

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
    "evaluate": _run_evaluate,
    "report": _run_report,
}


def _now() -> str:
    return _dt.datetime.now().isoformat(timespec="seconds")


def format_plan(proj: dict, study: Study) -> str:
    """The plan as text: stages, evaluation grid, projection."""

    def hms(s: float) -> str:
        s = int(round(s))
        return f"{s // 3600}h{s % 3600 // 60:02d}m" if s >= 3600 else f"{s // 60}m{s % 60:02d}s"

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
