"""`navtuner collect`: batch data and best values into runs/<collect.name>/, resumably."""

from __future__ import annotations

from typing import Annotated

import typer

from navtuner_cli.commands import complete_override
from navtuner_cli.errors import EXIT_EPISODE_ERRORS


def register(app: typer.Typer) -> None:
    app.command(
        "collect",
        context_settings={"allow_extra_args": False, "ignore_unknown_options": True},
    )(collect)


def collect(
    overrides: Annotated[
        list[str] | None,
        typer.Argument(
            help="Hydra overrides, e.g. collect=paper|paper7d|smoke collect.runs=6 "
            "collect.rhos=[0.75,1.5] collect.bins.max_depth=[1.5,3.0] executor.n_jobs=2 "
            "executor=dask executor.address=tcp://HOST:8786.",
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
            help="Replace a parameter's sweep recorded with a different config "
            "(after the new one is validated).",
        ),
    ] = False,
    quiet: Annotated[
        bool, typer.Option("--quiet", "-q", help="No progress bar; only the summary lines.")
    ] = False,
    plan_only: Annotated[
        bool,
        typer.Option("--plan", help="Run nothing; print what would run and how long it would take."),
    ] = False,
) -> None:
    """Collect batch data: sweep each parameter's bins per obstacle spacing rho.

    Uniform-density mazes, tuner observations recorded every 2 s; writes
    dataset.npz, best_values.json and the best-value curves (Fig. 4) under
    runs/<collect.name>/. Finished episodes are skipped on rerun.
    """
    from navtuner_cli.commands import recorded_command, resumable
    from navtuner_cli.commands.sweep import RESUME
    from navtuner_cli.pipelines.collection import run_collect

    overrides = list(overrides or [])
    if plan_only:
        from navtuner_cli.pipelines.planning import collect_plan_text

        typer.echo(collect_plan_text(overrides, retry_errors=retry_errors, force=force))
        return
    flags = [("--retry-errors", retry_errors), ("--force", force), ("--quiet", quiet)]
    command = recorded_command("collect", flags, overrides)
    with resumable(RESUME):
        report = run_collect(
            overrides, force=force, retry_errors=retry_errors, quiet=quiet, command=command
        )
    typer.echo(report.summary())
    holes = sum(max(0, r.total - r.done_total) for _, r in report.sweeps)
    if report.errors or holes:
        what = (f"{report.errors} episodes raised" if report.errors
                else f"{holes} episodes are recorded as errors")  # fmt: skip
        typer.echo(
            f"{what}; their tracebacks are in the ledgers and sweep.log files"
            " (rerun with --retry-errors)",
            err=True,
        )
        raise typer.Exit(EXIT_EPISODE_ERRORS)
