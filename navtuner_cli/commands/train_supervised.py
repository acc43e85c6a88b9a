"""`navtuner train supervised`: fit the classifier / regressor tuners on collected
samples (the job: `navtuner_cli.pipelines.supervised_training`)."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer

from navtuner_cli.commands import complete_override


def register(app: typer.Typer) -> None:
    app.command(
        "supervised",
        context_settings={"allow_extra_args": False, "ignore_unknown_options": True},
    )(supervised)


def supervised(
    overrides: Annotated[
        list[str] | None,
        typer.Argument(
            help="Hydra overrides, e.g. tuner=classifier_mlp tuner.supervised.epochs=30 "
            "tuner.observation=scan tuner.space=7d collect=paper seed=1.",
            autocompletion=complete_override,
        ),
    ] = None,
    data: Annotated[
        Path | None,
        typer.Option(
            "--data",
            help="Collect run folder holding dataset.npz and best_values.json "
            "(default: <paths.runs_dir>/<collect.name>).",
        ),
    ] = None,
    all_presets: Annotated[
        bool,
        typer.Option(
            "--all",
            help="Train all six presets (classifier and regressor x linear, mlp, cnn) "
            "with the same overrides.",
        ),
    ] = False,
    quiet: Annotated[
        bool, typer.Option("--quiet", "-q", help="No progress bar; only the summary lines.")
    ] = False,
) -> None:
    """Train supervised tuners (classifiers / regressors) on collected samples.

    Labels are the collection's best values at each sample's rho; per-epoch
    metrics go to train_log.csv, the model to <run>/models/<tuner.name>/model.pt.
    """
    from navtuner_cli.commands import resumable
    from navtuner_cli.pipelines.supervised_training import plan_training, train_job

    jobs = plan_training(list(overrides or []), data=data, all_presets=all_presets)
    for i, job in enumerate(jobs):
        kept = f"the {i} models trained before it are saved; " if i else ""
        with resumable(f"{job.name} was not saved; {kept}`{{command}}` trains again"):
            typer.echo(train_job(job, quiet=quiet))
