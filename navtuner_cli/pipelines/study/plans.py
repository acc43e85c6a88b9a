"""The study's plan: its scale file read and checked, its units and their costs.

Nothing is run or written here; `plan()` refuses a bad scale or override with one
line before any unit starts.
"""

from __future__ import annotations

import os
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path

from navtuner_cli.errors import NavTunerError
from navtuner_cli.pipelines.study.state import check_folder
from navtuner_cli.pipelines.study.units import (
    LEARNED,
    MADE_HERE,
    OWNED_KEYS,
    OWNED_PREFIXES,
    Cost,
    Study,
    Unit,
    load_yaml,
    new_id,
    scale_path,
)
from navtuner_cli.vocab import SUPERVISED_PRESETS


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


@dataclass
class _Planning:
    """What the stage planners share: the user's overrides, their composed config, the
    scale file's name for messages, the presets checked so far and the files to copy in."""

    overrides: list[str]
    base: object  # the composed config of the user's overrides alone
    where: str
    checked: set[str] = field(default_factory=set)
    inputs: dict[str, str] = field(default_factory=dict)  # path in the study -> source
    derived: list[str] = field(default_factory=list)  # presets the baselines stage writes
    done: set[str] = field(default_factory=set)  # units the study folder records as done

    def tuner(self, ovs: list[str]):
        from navtuner_cli.config import compose, to_object
        from navtuner_cli.tuners.registry import check_spec

        return check_spec(to_object(compose([*self.overrides, *ovs])).tuner)


def plan(
    scale: str,
    out: Path | str | None = None,
    overrides: Sequence[str] = (),
    extra_tuners: Sequence[str] = (),
) -> Study:
    """Read the scale, compose and check every stage's config; writes nothing."""
    from navtuner_cli.config import compose, refuse_owned, runs_dir

    path = scale_path(scale)
    data = load_yaml(path)
    overrides = list(overrides)
    refuse_owned(
        overrides,
        OWNED_PREFIXES,
        OWNED_KEYS,
        "reproduce sets {key} itself per stage (the scale's config); pass only "
        "settings every stage shares, such as executor=dask or executor.n_jobs=4",
    )
    base = compose(overrides)  # the user's overrides alone: a bad one fails here, once
    if out is None:
        out = runs_dir(base) / f"reproduce_{scale}"
    out = Path(os.path.abspath(os.path.expanduser(str(out))))
    state = check_folder(out, scale, overrides)  # before the slower composing below
    ctx = _Planning(overrides, base, f"{path.name}:")
    ctx.done = {k for k, v in ((state or {}).get("units") or {}).items() if v.get("done")}
    collect, settings, collect_sel = _collect_unit(ctx, data)
    units = [collect]
    units += _supervised_units(ctx, data, collect_sel, settings, collect.episodes)
    dqn_units = _dqn_units(ctx, data)
    units += dqn_units
    units += _baseline_units(ctx, data, dqn_units, out)
    evaluation, ev_units = _evaluation_units(ctx, data, extra_tuners)
    units += ev_units
    _check_seed_ranges(evaluation["seed_start"], max(evaluation["seeds"].values()), settings,
                       units, base)  # fmt: skip
    units.append(Unit("report", "report", [], costs=[Cost("report", 1, False)]))
    description = str(data.get("description", ""))
    study_id = str((state or {}).get("id") or new_id(scale))
    return Study(scale, out, overrides, units, evaluation, description, ctx.inputs, study_id)


def _collect_unit(ctx: _Planning, data: dict) -> tuple[Unit, dict, list[str]]:
    """Stage 1: the collection; with its settings and the overrides that select it."""
    from navtuner_cli.config import compose
    from navtuner_cli.pipelines.collection import collect_settings

    col = _strs(data.get("collect"), f"{ctx.where} collect")
    cfg = compose([*ctx.overrides, *col])
    s = collect_settings(cfg)
    n_col = len(s["rhos"]) * int(s["runs"]) * sum(len(s["bins"][p]) for p in s["parameters"])
    col_timeout = s["timeout"] if s["timeout"] is not None else float(cfg.episode.timeout)
    collect_sel = [o for o in col if o.split("=", 1)[0].lstrip("+~").split(".")[0] == "collect"]
    unit = Unit("collect", "collect", col, episodes=n_col,
                costs=[Cost(f"collect@{col_timeout:g}", n_col, True)],
                info={"name": s["name"], "runs": int(s["runs"])})  # fmt: skip
    return unit, s, collect_sel


def _supervised_units(ctx: _Planning, data: dict, collect_sel, s: dict, n_col: int) -> list[Unit]:
    """Stage 2: the six supervised presets on the collection's samples."""
    sup = _strs(data.get("supervised"), f"{ctx.where} supervised")
    units = []
    for preset in SUPERVISED_PRESETS:
        ovs = [*collect_sel, *sup, f"tuner={preset}"]
        t = ctx.tuner(ovs)
        ctx.checked.add(preset)
        # Costed at all `epochs`, the most it runs: with early stopping
        # (tuner.supervised.patience) where a training stops is known only once it has
        # (some presets stop within a third of their epochs, others run them all:
        # docs/findings/learned-tuners.md, "Supervised tuners, early stopping"), so the projection is an upper bound. The
        # rate it multiplies is per epoch run (runner._run_supervised).
        units.append(Unit("supervised", f"supervised/{preset}", ovs,
                          costs=[Cost(f"supervised:{t.arch}", t.supervised.epochs * n_col, False)],
                          info={"preset": preset, "collect": s["name"]}))  # fmt: skip
    return units


def _dqn_units(ctx: _Planning, data: dict) -> list[Unit]:
    """Stage 3: the DQN presets, each with its greedy curve and reference levels."""
    where = ctx.where
    dqn = data.get("dqn") or {}
    if not isinstance(dqn, dict) or not dqn:
        raise NavTunerError(f"{where} dqn must map DQN presets to their overrides")
    refs: set = set()
    units = []
    for preset, ovs in dqn.items():
        ovs = [*_strs(ovs, f"{where} dqn.{preset}"), f"tuner={preset}"]
        t = ctx.tuner(ovs)
        ctx.checked.add(preset)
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
    return units


def _baseline_units(ctx: _Planning, data: dict, dqn_units: list[Unit], out: Path) -> list[Unit]:
    """Stage 3b: the fixed settings the study finds itself, evaluated beside the tuners.

    - `static` maps preset names to `navtuner tune-static` overrides: a search on the
      training distribution (training maze, non-uniform, static.seed_start onwards),
      whose best setting becomes the fixed preset of that name;
    - `modes` names DQN presets whose dominant setting (over the greedy episodes of
      their last snapshot) becomes the fixed preset <preset>_mode."""
    where = ctx.where
    spec = data.get("baselines") or {}
    if not isinstance(spec, dict):
        raise NavTunerError(f"{where} baselines must map modes and static to their settings")
    unknown = sorted(set(spec) - {"modes", "static"})
    if unknown:
        raise NavTunerError(f"{where} baselines.{unknown[0]}: unknown; known: modes, static")
    units = _static_units(ctx, spec.get("static"), out)
    trained = {u.info["preset"]: u for u in dqn_units}
    for preset in _strs(spec.get("modes"), f"{where} baselines.modes"):
        if preset not in trained:
            raise NavTunerError(
                f"{where} baselines.modes: {preset} is not a DQN preset the study trains "
                f"({', '.join(trained)})"
            )
        if trained[preset].episodes == 0:  # no greedy snapshots evaluated
            raise NavTunerError(
                f"{where} baselines.modes: {preset} evaluates no greedy snapshots "
                "(tuner.dqn.eval_every=0): its mode has no episodes to come from"
            )
        mode = f"{preset}_mode"
        _derive(ctx, mode, f"{where} baselines.modes")
        units.append(Unit("baselines", f"baselines/{mode}", [], costs=[Cost("baselines", 1, False)],
                          info={"kind": "mode", "preset": preset, "mode": mode,
                                "train": f"train_{preset}"}))  # fmt: skip
    return units


def _derive(ctx: _Planning, name: str, where: str) -> None:
    """`name` is a preset the baselines stage writes: not one of the package's own."""
    from navtuner_cli.config import check_name
    from navtuner_cli.paths import conf_dir

    check_name("preset name", name)
    if (conf_dir() / "tuner" / f"{name}.yaml").is_file() or name in ctx.derived:
        raise NavTunerError(f"{where}: {name} is already a tuner preset; name the baseline otherwise")
    ctx.derived.append(name)


def _static_units(ctx: _Planning, spec, out: Path) -> list[Unit]:
    """The static searches: each a `tune-static` run into <study>/<name>/, costed at
    its trials x seeds x levels episodes (an upper bound: a setting drawn twice costs
    nothing the second time)."""
    from navtuner_cli.config import compose
    from navtuner_cli.pipelines.static_search import most_episodes, plan_static, static_settings

    where = f"{ctx.where} baselines.static"
    if spec is None:
        return []
    if not isinstance(spec, dict):
        raise NavTunerError(f"{where} must map preset names to tune-static overrides")
    units = []
    for name, ovs in spec.items():
        ovs = [*_strs(ovs, f"{where}.{name}"), f"static.name={name}"]
        _derive(ctx, str(name), where)
        unit_name = f"baselines/{name}"
        cfg = compose([*ctx.overrides, *ovs])
        s = static_settings(cfg)
        if unit_name not in ctx.done:  # checked as it will run (into the study), writing nothing
            plan_static([*ctx.overrides, f"paths.runs_dir={out}", *ovs], connect=False)
        n_ep = sum(most_episodes(s, f) for _, f in s["cells"])
        timeout = s["timeout"] if s["timeout"] is not None else float(cfg.episode.timeout)
        units.append(Unit("baselines", unit_name, ovs, episodes=n_ep,
                          costs=[Cost(f"static@{timeout:g}", n_ep, True)],
                          info={"kind": "static", "name": str(name), "space": s["space"],
                                "trials": int(s["trials"]), "seeds": list(s["seeds"])}))  # fmt: skip
    return units


def _evaluation_units(ctx: _Planning, data: dict, extra_tuners) -> tuple[dict, list[Unit]]:
    """Stage 4: one sweep per scene, every tuner on the same seeds; with the evaluation's
    summary (scenes, levels, tuners, seeds per scene, first seed)."""
    from navtuner_cli.config import compose, runs_dir
    from navtuner_cli.experiment.cells import format_value

    where = ctx.where
    ev = data.get("evaluation") or {}
    ev_ovs = _strs(ev.get("overrides"), f"{where} evaluation.overrides")
    levels = ev.get("levels")
    if not isinstance(levels, list) or not levels:
        raise NavTunerError(f"{where} evaluation.levels must be a list of obstacle fractions")
    tuners = list(dict.fromkeys([*_strs(ev.get("tuners"), f"{where} evaluation.tuners"),
                                 *ctx.derived, *extra_tuners]))  # fmt: skip
    if not tuners:
        raise NavTunerError(f"{where} evaluation.tuners is empty")
    seed_start = _int(ev.get("seed_start"), f"{where} evaluation.seed_start")
    scenes = ev.get("scenes")
    if not isinstance(scenes, dict) or not scenes:
        raise NavTunerError(f"{where} evaluation.scenes must map scene names to their worlds")
    axes = format_value({"obstacles.fraction": [float(x) for x in levels], "tuner": tuners})
    trained = set(ctx.checked)  # the supervised and DQN presets of stages 2 and 3
    seeds_of: dict[str, int] = {}
    units = []
    for scene, sc in scenes.items():
        if not isinstance(sc, dict):
            raise NavTunerError(f"{where} evaluation.scenes.{scene} must hold overrides and seeds")
        n = _int(sc.get("seeds"), f"{where} evaluation.scenes.{scene}.seeds", 1)
        seeds_of[scene] = n
        ovs = [*ev_ovs, *_strs(sc.get("overrides"), f"{where} evaluation.scenes.{scene}.overrides"),
               f"sweep.name=eval_{scene}", f"sweep.axes={axes}", f"sweep.seeds={n}",
               f"sweep.seed_start={seed_start}"]  # fmt: skip
        c = compose([*ctx.overrides, *ovs])
        for tname in tuners:  # every other tuner preset exists and is well formed (once)
            if tname not in ctx.checked and tname not in ctx.derived:
                t = ctx.tuner([*ovs, f"tuner={tname}"])
                if t.kind in LEARNED:
                    raise NavTunerError(
                        f"tuner {tname} ({t.kind}) is not one the study trains: reproduce "
                        f"evaluates its own {t.kind} tuners ({', '.join(sorted(trained))}); "
                        "--tuner adds presets of other kinds, such as static"
                    )
                if t.kind not in MADE_HERE:  # the study copies in the file it reads
                    ctx.inputs.update(_tuner_inputs(t, tname, runs_dir(ctx.base)))
                ctx.checked.add(tname)
        n_ep = n * len(levels) * len(tuners)
        units.append(Unit("evaluate", f"evaluate/{scene}", ovs, episodes=n_ep,
                          costs=[Cost(f"evaluate:{c.world.name}@{c.episode.timeout:g}", n_ep, True)],
                          info={"scene": scene, "world": str(c.world.name)}))  # fmt: skip
    evaluation = {
        "scenes": list(scenes),
        "levels": [float(x) for x in levels],
        "tuners": tuners,
        "seeds": seeds_of,
        "seed_start": seed_start,
    }
    return evaluation, units


def _tuner_inputs(spec, name: str, runs: Path) -> dict[str, str]:
    """The file a tuner the study does not make reads (a static tuner's
    static_best.json): the newest under the user's runs folder, or the configured
    one (never a shipped one), copied into <study>/inputs/<name>/ so the study keeps
    what it evaluated."""
    from navtuner_cli.tuners.lookup import resolve

    got = resolve(spec, runs, shipped=False)
    files = {}
    for attr in ("model", "best_values"):
        path = getattr(got, attr, "")
        if path:
            files[f"inputs/{name}/{Path(path).name}"] = str(Path(path).resolve())
    return files


def _check_seed_ranges(start: int, n: int, collect: dict, units: list[Unit], base) -> None:
    """Evaluation seeds overlap no seed of the collection, the greedy evaluations, the
    DQN training rollouts or a static search (static.seed_start, static.seeds)."""
    from navtuner_cli.pipelines.dqn_training import TRAIN_SEED_BASE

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
        if u.info.get("kind") == "static":
            used += [(f"{u.name} search", int(x), 1) for x in u.info["seeds"]]
    for what, lo, count in used:
        if lo < start + n and start < lo + count:
            raise NavTunerError(
                f"evaluation seeds {start}-{start + n - 1} overlap the {what} seeds "
                f"{lo}-{lo + count - 1}: move evaluation.seed_start"
            )
