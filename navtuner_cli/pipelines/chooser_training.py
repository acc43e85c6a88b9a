"""Training a per-episode chooser over a library (the job behind
`navtuner library train-chooser`; the learner is navtuner_cli.learn.chooser).

The training problems are those the library was built on (its runs: every member
run on the same problems, each episode keeping its tuner observations, as
`experiment=family_train` records them): per problem, the first egocircle of
member 0's episode and the outcome of every member. Each training seed draws its
own validation split and initial weights; the model, its history and its
held-out metrics go to <out>/models/<name>/ and <out>/.
"""

from __future__ import annotations

import csv
import dataclasses
import json
from pathlib import Path

import numpy as np

from navtuner_cli import atomic
from navtuner_cli.errors import NavTunerError
from navtuner_cli.policy import checkpoint
from navtuner_cli.policy import library as lib
from navtuner_cli.runfolder import MODEL_FILE


def training_data(table: dict, runs: list[Path] | None = None):
    """(x (n, bins), y (n, K), problems) for the library `table`, from its runs (or
    `runs`): member 0's first egocircle and every member's outcome per problem."""
    from analysis import library, loading, paired
    from navtuner_cli.learn.dataset import first_samples

    runs = [Path(r) for r in (runs or table.get("runs") or [])]
    if not runs:
        raise NavTunerError("the library names no runs: give the run folders it was built from")
    missing = [str(r) for r in runs if not r.exists()]
    if missing:
        raise NavTunerError(f"no run folder {missing[0]} (the library's runs are needed to train)")
    df = loading.load(runs)
    s, _ = library.success_matrix(df)
    names = lib.member_names(table)
    absent = [n for n in names if n not in s.columns]
    if absent:
        raise NavTunerError(
            f"member {absent[0]!r} has no episodes on the shared problems of {runs[0]}"
        )
    d = paired.fixed_rows(df)
    first = d[d["config"] == names[0]].drop_duplicates(["scene", "level", "world_index", "seed"])
    idx = zip(first["scene"], first["level"], first["world_index"], first["seed"], strict=True)
    key_of = dict(zip(idx, first["key"], strict=True))
    ledgers = [p for r in runs for p in loading.find_ledgers(r) if p.suffix == ".sqlite"]
    ego = first_samples(ledgers, key_of.values())
    rows = [(i, key_of.get(idx)) for i, idx in enumerate(s.index)]
    kept = [i for i, key in rows if key in ego]
    if len(kept) < len(rows):
        raise NavTunerError(
            f"{len(rows) - len(kept)} of member {names[0]!r}'s episodes have no recorded "
            "observations: run it with sweep.episode_fn=navtuner_cli.learn.dataset:collect_episode"
        )
    x = np.stack([ego[key] for _, key in rows])
    y = s[names].to_numpy(bool)
    return x, y, s.index


def train(
    library_path: Path, name: str, seed: int, out: Path, settings=None, runs=None, log=None
) -> dict:
    """Train one chooser; returns its metrics (also in <out>/metrics.json)."""
    from navtuner_cli.learn import chooser as C

    table = lib.read(library_path)
    settings = settings or C.ChooserSettings()
    x, y, problems = training_data(table, runs)
    model, metrics, history = C.train(x, y, settings, seed=seed, log=log)
    # Whether the first observation predicts the member that succeeds at all, measured
    # out of fold on every problem (the validation split above is a quarter of them).
    metrics["cross_validated"] = C.cross_validated(x, y, settings, seed=seed)
    seeds = problems.get_level_values("seed")
    meta = checkpoint.standard_meta(
        kind=C.KIND,
        arch=settings.arch,
        observation="egocircle",
        net=model.net_cfg,
        margin=settings.margin,
        library={**table, "source": str(library_path)},
        train_seed=int(seed),
        settings={
            k: (list(v) if isinstance(v, tuple) else v)
            for k, v in dataclasses.asdict(settings).items()
        },  # fmt: skip
        problems=int(len(x)),
        problem_seeds=[int(seeds.min()), int(seeds.max())],
        metrics=metrics,
    )
    out = Path(out)
    checkpoint.save(out / "models" / name / MODEL_FILE, model.state(), meta)
    with atomic.atomic_write(out / "history.csv", "w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=list(history[0]))
        w.writeheader()
        w.writerows(history)
    atomic.write_json(
        out / "metrics.json", {"name": name, "train_seed": int(seed), **metrics}, indent=2
    )
    return metrics


def metrics_text(metrics: dict) -> str:
    v = metrics["validation"]
    share = ", ".join(f"{100 * s:.0f}" for s in v["chosen_share"])
    text = (
        f"held-out {v['n']} problems: chosen {100 * v['sr_chosen']:.1f} %, member 0 "
        f"{100 * v['sr_member0']:.1f} %, best-of-K {100 * v['sr_best_of_k']:.1f} % "
        f"(members chosen, %: {share}); kept epoch {metrics['kept_epoch']} of "
        f"{metrics['epochs_run']} ({metrics['stop']})"
    )
    cv = metrics.get("cross_validated")
    if cv:
        o = cv["outcome"]
        disc = ", ".join(
            f"member {j + 1}: {a:.2f} on {n}"
            for j, (a, n) in enumerate(zip(cv["auc_discordant"], cv["discordant"], strict=True))
        )
        text += (
            f"\n{cv['folds']}-fold out of sample, all {o['n']} problems: chosen {100 * o['sr_chosen']:.1f} %, "
            f"member 0 {100 * o['sr_member0']:.1f} %; AUC of the discordant choice ({disc} "
            "problems where only one of member 0 and it succeeds; 0.5 = no signal)"
        )
    return text


def dumps(metrics: dict) -> str:
    return json.dumps(metrics, indent=2)
