"""`navtuner train supervised`: fit the classifier / regressor tuners on collected samples.

Inputs are the samples of a `navtuner collect` run (dataset.npz), built into
model inputs with the functions the tuners call when they act
(`learn.dataset.training_arrays` -> `policy.networks.obs_vector`, `build_inputs`);
the label of a sample is the best value of each parameter of `tuner.space` at
the rho of its episode (best_values.json of the same run). Every sample counts,
whatever bin its episode held and however it ended: the label depends on the
scene only.

Output, per tuner preset, under the collect run (where the tuner lookup
runs/**/models/<tuner.name>/model.pt finds it):

    <run>/models/<tuner.name>/model.pt        checkpoint (policy.checkpoint)
    <run>/models/<tuner.name>/train_log.csv   epoch, train_loss, val_loss, val_acc_<param>...,
                                              stop (empty but on the last row: how
                                              training ended, e.g. "stopped at epoch 23:
                                              no val-loss gain for 10 epochs")

Both appear together when training ends; a refused input writes nothing.
`tuner.supervised.patience` (null: off) stops training early; the kept model is the
epoch of lowest validation loss either way.
"""

from __future__ import annotations

import csv
import time
from dataclasses import asdict, dataclass
from pathlib import Path

from navtuner_cli import atomic
from navtuner_cli.errors import NavTunerError
from navtuner_cli.progress import progress_bar
from navtuner_cli.runfolder import MODELS_DIR
from navtuner_cli.runfolder import TRAIN_LOG_FILE as LOG_FILE
from navtuner_cli.spec import without_added_defaults
from navtuner_cli.vocab import SUPERVISED_KINDS, SUPERVISED_PRESETS


@dataclass
class TrainJob:
    """One validated training run: its tuner config, data and output folder."""

    name: str
    spec: object  # TunerSpec
    seed: int
    names: tuple[str, ...]
    data: object  # learn.dataset.Dataset
    table: dict
    best_values: Path
    out_dir: Path
    study: str = ""  # the id of the study it trains for (paths.study), kept in the model


def _tuner_group_override(overrides: list[str]) -> str | None:
    for ov in overrides:
        key = ov.split("=", 1)[0].lstrip("+~")
        if key == "tuner" or key.startswith("tuner@"):
            return ov
    return None


def plan_training(
    overrides: list[str], data: Path | None = None, all_presets: bool = False
) -> list[TrainJob]:
    """Compose and check every training run, load the data; writes nothing."""
    from analysis import value_selection
    from navtuner_cli.config import compose, runs_dir, to_object
    from navtuner_cli.experiment.sweep import check_writable
    from navtuner_cli.learn import dataset
    from navtuner_cli.params import space
    from navtuner_cli.pipelines.collection import BEST_VALUES_FILE
    from navtuner_cli.tuners.registry import check_spec

    if all_presets:
        given = _tuner_group_override(overrides)
        if given is not None:
            raise NavTunerError(f"--all trains the six supervised presets: drop {given}")
        configs = [compose([*overrides, f"tuner={p}"]) for p in SUPERVISED_PRESETS]
    else:
        configs = [compose(overrides)]
    objs = [to_object(c) for c in configs]
    for obj in objs:
        check_spec(obj.tuner)
        if obj.tuner.kind not in SUPERVISED_KINDS:
            raise NavTunerError(
                f"tuner {obj.tuner.name!r} is of kind {obj.tuner.kind!r}, not a supervised "
                f"tuner: use tuner={'|'.join(SUPERVISED_PRESETS)} or --all"
            )
    first = objs[0]
    data_dir = (
        Path(data).expanduser() if data is not None else runs_dir(configs[0]) / first.collect.name
    )
    ds = dataset.load(data_dir)
    bv_path = ds.path.parent / BEST_VALUES_FILE
    if not bv_path.is_file():
        raise NavTunerError(
            f"no {BEST_VALUES_FILE} next to the dataset in {bv_path.parent}: "
            "rerun `navtuner collect`"
        )
    table = value_selection.read(bv_path)
    out_root = bv_path.parent / MODELS_DIR
    check_writable(out_root)
    jobs = []
    for obj, cfg in zip(objs, configs, strict=True):
        spec = obj.tuner
        names = space(spec.space)
        dataset.labels(ds.rho, table, names, source=str(bv_path))  # refuses missing curves
        have = ds.X_ego.shape[1] if spec.observation == "egocircle" else ds.X_scan.shape[1]
        want = obj.planner.egocircle_bins if spec.observation == "egocircle" else obj.sensor.rays
        if have != want:
            raise NavTunerError(
                f"{ds.path} holds {have} {spec.observation} values per sample, the config's "
                f"episodes give {want}: the tuner could not act on them"
            )
        jobs.append(
            TrainJob(
                name=spec.name,
                spec=spec,
                seed=int(obj.seed),
                names=names,
                data=ds,
                table=table,
                best_values=bv_path,
                out_dir=out_root / spec.name,
                study=str(cfg.paths.study),
            )
        )
    if len({j.name for j in jobs}) != len(jobs):
        raise NavTunerError("two training runs share a tuner.name; their models would collide")
    return jobs


def _csv_row(row: dict, names, stop: str = "") -> dict:
    out = {
        "epoch": row["epoch"],
        "train_loss": row.get("losses/train"),
        "val_loss": row.get("losses/val", ""),
    }
    for n in names:
        out[f"val_acc_{n}"] = row.get(f"val/accuracy/{n}", "")
    out["stop"] = stop
    return out


@dataclass
class TrainResult:
    """What one training did: its summary line, the epochs it ran and the one it kept."""

    line: str
    epochs_run: int
    epochs: int  # tuner.supervised.epochs, the most it could run
    best_epoch: int
    stop: dict  # learn.supervised.stop_info


def train_job(job: TrainJob, quiet: bool = False) -> str:
    """Train one tuner, save model.pt and train_log.csv; return the summary line."""
    return run_job(job, quiet=quiet).line


def run_job(job: TrainJob, quiet: bool = False) -> TrainResult:
    """`train_job` with what the training did (the study measures its rate from the
    epochs it ran)."""
    from navtuner_cli import params as P
    from navtuner_cli.learn.dataset import training_arrays
    from navtuner_cli.learn.supervised import train_supervised
    from navtuner_cli.policy import checkpoint

    t0 = time.perf_counter()
    spec, sup = job.spec, job.spec.supervised
    X, y = training_arrays(job.data, job.table, job.names, spec.observation, str(job.best_values))
    n_obs = X.shape[1] - len(job.names)
    made = [d for d in (job.out_dir.parent, job.out_dir) if not d.exists()]
    job.out_dir.mkdir(parents=True, exist_ok=True)
    log_path = job.out_dir / LOG_FILE
    fields = ["epoch", "train_loss", "val_loss", *[f"val_acc_{n}" for n in job.names], "stop"]
    patience = None if sup.patience is None else int(sup.patience)
    progress, task = _progress(job.name, int(sup.epochs), quiet)
    try:
        # the log appears, whole, only with the model
        with atomic.atomic_write(log_path, newline="") as fh:
            writer = csv.DictWriter(fh, fieldnames=fields)
            writer.writeheader()
            held: list[dict] = []  # the newest row, written when the next one comes or
            # with the stop reason once training ends (only then is it known to be last)

            def log(row: dict) -> None:
                if held:
                    writer.writerow(_csv_row(held.pop(), job.names))
                held.append(row)
                if progress is not None:
                    val = row.get("losses/val")
                    progress.update(
                        task,
                        advance=1,
                        loss=f"{row['losses/train']:.4f}",
                        val="-" if val is None else f"{val:.4f}",
                    )

            model, metrics = train_supervised(
                X,
                y,
                job.names,
                spec.arch,
                spec.kind,
                epochs=int(sup.epochs),
                lr=float(sup.lr),
                batch_size=int(sup.batch_size),
                val_fraction=float(sup.val_fraction),
                seed=job.seed,
                log=log,
                n_obs=n_obs,
                hidden=list(spec.hidden),
                # The egocircle wraps around at +-pi; the scan's field of view does not.
                circular=spec.observation == "egocircle",
                optimizer=str(sup.optimizer),
                momentum=float(sup.momentum),
                weight_decay=float(sup.weight_decay),
                groups=job.data.episode,
                patience=patience,
                min_delta=float(sup.min_delta),
            )
            stop = metrics["stop"]
            if held:
                writer.writerow(_csv_row(held.pop(), job.names, stop["reason"]))
            model_path = model.save(
                job.out_dir / "model.pt",
                space=spec.space,
                observation=spec.observation,
                tuner=spec.name,
                data=str(job.data.path.resolve()),
                best_values=str(job.best_values.resolve()),
                n_samples=len(job.data),
                seed=job.seed,
                config_hash=checkpoint.config_hash(without_added_defaults(asdict(spec))),
                best_epoch=metrics["best_epoch"],
                epochs_run=len(metrics["history"]),
                stop=stop,
                **({"study": job.study} if job.study else {}),
            )
    finally:
        if progress is not None:
            progress.stop()
        for d in reversed(made):  # an interrupted first training leaves no empty folders
            if d.is_dir() and not any(d.iterdir()):
                d.rmdir()
    final = metrics["final"]
    kept = "lowest val loss" if metrics["n_val"] else "the last: no validation split"
    parts = [
        f"{job.name}: {spec.kind} {spec.arch} on {spec.observation}, {metrics['n_train']} train /"
        f" {metrics['n_val']} val samples, {stop['reason']}, kept epoch"
        f" {metrics['best_epoch']} ({kept});"
        f" train loss {final.get('losses/train', float('nan')):.4f}"
    ]
    if "losses/val" in final:
        acc = ", ".join(f"{P.SYMBOLS[n]} {final[f'val/accuracy/{n}']:.0%}" for n in job.names)
        parts.append(f"val loss {final['losses/val']:.4f}, val accuracy {acc}")
    parts.append(f"-> {model_path} [{time.perf_counter() - t0:.1f} s]")
    return TrainResult(
        line="; ".join(parts[:-1]) + " " + parts[-1],
        epochs_run=len(metrics["history"]),
        epochs=int(sup.epochs),
        best_epoch=int(metrics["best_epoch"]),
        stop=stop,
    )


def _progress(name: str, epochs: int, quiet: bool):
    return progress_bar(name, epochs, quiet, {"loss": "train loss", "val": "val loss"}, eta=False)
