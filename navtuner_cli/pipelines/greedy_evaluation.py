"""Greedy learning curves of a DQN training, with reference levels.

A training saves its greedy policy every `tuner.dqn.eval_every` rollouts
(`snapshots/model_rNNNNNN.pt`, rollout 0 being the untrained net). Each
snapshot is evaluated here on the same held-out episodes: the training
distribution (the training maze, non-uniform clutter at 100 %, the training
time limit and no-progress cut-off), seeds `eval_seed_start` ..
`eval_seed_start + eval_episodes - 1`, disjoint from the training rollouts'
seeds (>= 2^30) and from collection (0-49) and final evaluation (100000+).

The same seeds are run once with fixed configurations as reference levels:
DV and the four corners of d_LA {1.5, 3.0} m x f_GP {0.5, 1.0} Hz; the best of
those on these seeds ("best fixed", chosen in hindsight, so slightly
flattering) is the bar a learned tuner should clear.

Every evaluation is an ordinary sweep (ledger, resumable, parallel): one per
snapshot under `runs/<training>/greedy_eval/rNNNNNN/`, and the reference under
`runs/greedy_reference/<hash>/`, shared by every training with the same
episode settings. The results are summarised in `eval_log.csv` and
`eval_reference.csv` beside the training log, and drawn in `greedy_curve.png`.
"""

from __future__ import annotations

import csv
import math
from dataclasses import dataclass
from pathlib import Path

from navtuner_cli import atomic
from navtuner_cli.errors import NavTunerError
from navtuner_cli.learn.training_world import eval_worlds, train_world
from navtuner_cli.pipelines.dqn_training import TrainSetup, snapshots
from navtuner_cli.runfolder import EVAL_COLUMNS, EVAL_LOG  # noqa: F401 - re-exported
from navtuner_cli.runfolder import EVAL_REFERENCE_COLUMNS as REFERENCE_COLUMNS
from navtuner_cli.runfolder import EVAL_REFERENCE_FILE as REFERENCE_FILE
from navtuner_cli.runfolder import GREEDY_CURVE_FILE as CURVE_FILE

REFERENCE_AXES = {
    "tuner.params.max_depth": [1.5, 3.0],
    "tuner.params.planner_frequency": [0.5, 1.0],
}


@dataclass
class GreedyEval:
    log_path: Path
    reference_path: Path
    curve_path: Path | None
    rows: list[dict]
    reference: list[dict]
    episodes_run: int


def _episode_overrides(setup: TrainSetup) -> list[str]:
    from navtuner_cli.experiment.cells import format_value

    d = setup.spec.tuner.dqn
    ovs = [
        *train_world(setup.overrides),
        *setup.overrides,
        f"episode.timeout={float(d.episode_timeout)}",
        f"episode.no_progress_timeout={float(d.no_progress_timeout)}",
        f"sweep.seed_start={int(d.eval_seed_start)}",
        f"seed={int(setup.spec.seed)}",
    ]
    if d.world_indices:  # one episode in each of eval_episodes training worlds
        worlds = eval_worlds(d.world_indices, int(d.eval_episodes))
        ovs += ["sweep.seeds=1", "sweep.axes=" + format_value({"world.index": worlds})]
    else:
        ovs.append(f"sweep.seeds={int(d.eval_episodes)}")
    return ovs


def _reference_overrides(setup: TrainSetup) -> list[str]:
    from navtuner_cli.experiment.cells import format_value

    # Tuner settings of the training do not reach the fixed reference, so every
    # training with the same episodes shares it.
    keep = [o for o in _episode_overrides(setup) if not o.lstrip("+~").startswith("tuner")]
    return [*keep, "tuner=fixed", "sweep.name=greedy_reference",
            "sweep.axes=" + format_value(REFERENCE_AXES)]  # fmt: skip


def _run(overrides, run_dir: Path, quiet: bool) -> int:
    from navtuner_cli.experiment.sweep import execute, plan_sweep

    # An episode that raised last time runs again: a curve point must not silently
    # rest on fewer episodes than its neighbours.
    plan = plan_sweep(overrides, run_dir=run_dir, retry_errors=True)
    if not plan.todo:
        if plan.executor is not None:
            plan.executor.close()
        return 0
    rep = execute(plan, quiet=quiet, command="navtuner train dqn (greedy evaluation)")
    if rep.errors:
        raise NavTunerError(
            f"{rep.errors} greedy-evaluation episodes raised (tracebacks in "
            f"{rep.run_dir}/sweep.log); fix the cause and rerun: finished episodes are kept"
        )
    return len(plan.todo)


def _tally(run_dir: Path, group=None) -> dict:
    """Successes, episodes and mean SPL per group key of a sweep's finished episodes."""
    from navtuner_cli.experiment.ledger import Ledger

    out: dict = {}
    with Ledger(run_dir, create=False) as ledger:
        for rec in ledger.records():
            if rec["status"] != "done":
                continue
            key = group(rec) if group else None
            t = out.setdefault(key, {"episodes": 0, "successes": 0, "spl": 0.0})
            res = rec["result"]
            t["episodes"] += 1
            t["successes"] += res["outcome"] == "success"
            t["spl"] += float(res.get("spl") or 0.0)
    return out


def _rate(t: dict) -> dict:
    from navtuner_cli.stats import wilson_interval

    n, k = t["episodes"], t["successes"]
    lo, hi = wilson_interval(k, n)
    return {
        "episodes": n,
        "successes": k,
        "sr": f"{k / n:.4f}" if n else "",
        "sr_lo": f"{lo:.4f}" if n else "",
        "sr_hi": f"{hi:.4f}" if n else "",
    }


def evaluate(setup: TrainSetup, quiet: bool = False, plot: bool = True) -> GreedyEval:
    """Evaluate every snapshot of `setup` not yet evaluated, and the reference;
    write eval_log.csv, eval_reference.csv and the curve."""
    from navtuner_cli.config import compose, runs_dir
    from navtuner_cli.experiment.sweep import config_hash

    snaps = snapshots(setup.out_dir)
    if not snaps:
        raise FileNotFoundError(f"no greedy snapshots under {setup.out_dir}")
    base = _episode_overrides(setup)
    root = setup.out_dir.parent.parent / "greedy_eval"
    ran = 0
    rows = []
    for rollouts, path in snaps:
        run_dir = root / f"r{rollouts:06d}"
        ovs = [*base, f"tuner.model={path.resolve()}", f"sweep.name=greedy_r{rollouts:06d}"]
        ran += _run(ovs, run_dir, quiet)
        t = _tally(run_dir).get(None, {"episodes": 0, "successes": 0, "spl": 0.0})
        spl = t["spl"] / t["episodes"] if t["episodes"] else math.nan
        rows.append({"rollout": rollouts, **_rate(t), "spl": f"{spl:.4f}"})
    ref_ovs = _reference_overrides(setup)
    ref_cfg = compose(ref_ovs)
    ref_dir = runs_dir(ref_cfg) / "greedy_reference" / config_hash(ref_cfg)[:8]
    ran += _run(ref_ovs, ref_dir, quiet)

    def config(rec):
        p = rec["spec"]["tuner"]["params"]
        return (float(p.get("max_depth", 3.0)), float(p.get("planner_frequency", 1.0)))

    tallies = _tally(ref_dir, config)
    reference = []
    for (d_la, f_gp), t in sorted(tallies.items()):
        reference.append({
            "config": f"d_LA {d_la:g} m, f_GP {f_gp:g} Hz", "max_depth": d_la,
            "planner_frequency": f_gp, **_rate(t), "dv": int((d_la, f_gp) == (3.0, 1.0)), "best": 0,
        })  # fmt: skip
    if reference:
        max(reference, key=lambda r: (r["successes"], r["dv"]))["best"] = 1
    out = setup.out_dir
    _write_csv(out / EVAL_LOG, EVAL_COLUMNS, rows)
    _write_csv(out / REFERENCE_FILE, REFERENCE_COLUMNS, reference)
    curve = None
    if plot:
        from analysis.training_curves import plot_greedy_curve

        curve = plot_greedy_curve(rows, reference, out / CURVE_FILE, setup.spec.tuner.name)
    return GreedyEval(out / EVAL_LOG, out / REFERENCE_FILE, curve, rows, reference, ran)


def _write_csv(path: Path, columns, rows) -> None:
    with atomic.atomic_write(path, newline="", perms=0o644) as fh:
        w = csv.DictWriter(fh, fieldnames=list(columns))
        w.writeheader()
        w.writerows(rows)
