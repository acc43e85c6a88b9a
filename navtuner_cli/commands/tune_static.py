"""`navtuner tune-static`: the best fixed parameters per scene, by Bayesian optimisation."""

from __future__ import annotations

from typing import Annotated

import typer

from navtuner_cli.commands import complete_override
from navtuner_cli.errors import EXIT_EPISODE_ERRORS


def register(app: typer.Typer) -> None:
    app.command(
        "tune-static",
        context_settings={"allow_extra_args": False, "ignore_unknown_options": True},
    )(tune_static)


def tune_static(
    overrides: Annotated[
        list[str] | None,
        typer.Argument(
            help="Hydra overrides, e.g. static.space=2d|7d static.trials=30 static.seeds=40 "
            "static.per=level|world static.worlds=[maze] static.levels=[1.0] "
            "obstacles.rho=0.75 obstacles=nonuniform executor.n_jobs=2.",
            autocompletion=complete_override,
        ),
    ] = None,
    retry_errors: Annotated[
        bool, typer.Option("--retry-errors", help="Run again the episodes recorded as errors.")
    ] = False,
    force: Annotated[
        bool,
        typer.Option(
            "--force",
            help="Replace a study recorded with other settings (after the new one is validated).",
        ),
    ] = False,
    quiet: Annotated[
        bool, typer.Option("--quiet", "-q", help="No progress bars or per-batch lines.")
    ] = False,
    plan_only: Annotated[
        bool,
        typer.Option("--plan", help="Run nothing; print what would run and how long it would take."),
    ] = False,
) -> None:
    """Search the best fixed parameters (optuna TPE) per world or per (world, level).

    Every trial runs one fixed setting on the same training seeds (default
    20000-20039); the objective is the success rate, SPL breaking ties. Writes
    static_best.json (used by tuner=static), static_trials.csv and
    static_search.png under runs/<static.name>/. A rerun continues the studies.
    """
    from navtuner_cli.commands import recorded_command
    from navtuner_cli.pipelines.static_search import run_static

    overrides = list(overrides or [])
    if plan_only:
        from navtuner_cli.pipelines.planning import static_plan_text

        typer.echo(static_plan_text(overrides, force=force))
        return
    flags = [("--retry-errors", retry_errors), ("--force", force), ("--quiet", quiet)]
    command = recorded_command("tune-static", flags, overrides)
    say = None if quiet else (lambda msg: typer.echo(msg, err=True))
    report = run_static(
        overrides, force=force, retry_errors=retry_errors, quiet=quiet, command=command, say=say
    )
    typer.echo(report.summary())
    if report.errors:
        typer.echo(
            f"{report.errors} episodes raised and failed their trials; their tracebacks are in "
            "the studies' ledgers and sweep.log files (rerun with --retry-errors)",
            err=True,
        )
        raise typer.Exit(EXIT_EPISODE_ERRORS)
