"""The study's plan: its scale file read and checked, its units and their costs.

Nothing is run or written here; `plan()` refuses a bad scale or override with one
line before any unit starts.
"""

from __future__ import annotations

import os
from collections.abc import Sequence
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


def plan(
    scale: str,
    out: Path | str | None = None,
    overrides: Sequence[str] = (),
    extra_tuners: Sequence[str] = (),
) -> Study:
    """Read the scale, compose and check every stage's config; writes nothing."""
    from navtuner_cli.config import compose, refuse_owned, runs_dir, to_object
    from navtuner_cli.pipelines.collection import collect_settings
    from navtuner_cli.tuners.registry import check_spec

    path = scale_path(scale)
    data = load_yaml(path)
    where = f"{path.name}:"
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
    check_folder(out, scale, overrides)  # before the slower composing below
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
    from navtuner_cli.experiment.cells import format_value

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
                if t.kind in LEARNED:
                    raise NavTunerError(
                        f"tuner {tname} ({t.kind}) is not one the study trains: reproduce "
                        f"evaluates its own {t.kind} tuners ({', '.join(sorted(trained))}); "
                        "--tuner adds presets of other kinds, such as static"
                    )
                if t.kind not in MADE_HERE:  # the study copies in the file it reads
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
    for what, lo, count in used:
        if lo < start + n and start < lo + count:
            raise NavTunerError(
                f"evaluation seeds {start}-{start + n - 1} overlap the {what} seeds "
                f"{lo}-{lo + count - 1}: move evaluation.seed_start"
            )
