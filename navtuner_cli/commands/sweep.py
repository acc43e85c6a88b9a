"""`navtuner sweep`: run a grid of episodes into runs/<sweep.name>/, resumably."""

from __future__ import annotations

from typing import Annotated

import typer

from navtuner_cli.commands import complete_override
from navtuner_cli.errors import EXIT_EPISODE_ERRORS, NavTunerError

# Said on Ctrl-C: every finished episode is a committed ledger record, a rerun skips it.
RESUME = "finished episodes are kept in the ledger; `{command}` runs the rest"


def register(app: typer.Typer) -> None:
    app.command(
        "sweep",
        context_settings={"allow_extra_args": False, "ignore_unknown_options": True},
    )(sweep)


def sweep(
    overrides: Annotated[
        list[str] | None,
        typer.Argument(
            help="Hydra overrides, e.g. sweep.name=demo sweep.seeds=20 executor.n_jobs=2 "
            "experiment=smoke, and the grid: 'sweep.axes={world: [maze], "
            "obstacles.fraction: [0, 0.5]}'.",
            autocompletion=complete_override,
        ),
    ] = None,
    multirun: Annotated[
        bool,
        typer.Option(
            "--multirun",
            "-m",
            help="Hydra multirun: one sweep per combination of comma-separated overrides "
            "(tuner=fixed,oracle), launched by hydra/launcher=basic|joblib|submitit_local|slurm.",
        ),
    ] = False,
    retry_errors: Annotated[
        bool, typer.Option("--retry-errors", help="Run again the episodes recorded as errors.")
    ] = False,
    force: Annotated[
        bool,
        typer.Option(
            "--force",
            help="Replace an existing sweep of this name that has a different config "
            "(after the new one is validated).",
        ),
    ] = False,
    quiet: Annotated[
        bool, typer.Option("--quiet", "-q", help="No progress bar; only the summary line.")
    ] = False,
    plan_only: Annotated[
        bool,
        typer.Option("--plan", help="Run nothing; print what would run and how long it would take."),
    ] = False,
) -> None:
    """Run the episodes of a sweep grid in parallel; finished episodes are skipped on rerun."""
    from navtuner_cli.commands import recorded_command, resumable, tuner_note
    from navtuner_cli.experiment.sweep import run_multirun, run_sweep

    overrides = list(overrides or [])
    if plan_only:
        if multirun:
            raise NavTunerError("--plan plans one sweep: drop -m and give the grid as sweep.axes")
        from navtuner_cli.pipelines.planning import sweep_plan_text

        typer.echo(sweep_plan_text(overrides, retry_errors=retry_errors, force=force))
        return
    flags = [("-m", multirun), ("--retry-errors", retry_errors)]
    flags += [("--force", force), ("--quiet", quiet)]
    command = recorded_command("sweep", flags, overrides)
    with resumable(RESUME):
        if multirun:
            reports = run_multirun(
                overrides, force=force, retry_errors=retry_errors, quiet=quiet, command=command,
                note=tuner_note(quiet),
            )
        else:
            reports = [
                run_sweep(
                    overrides, force=force, retry_errors=retry_errors, quiet=quiet, command=command,
                    note=tuner_note(quiet),
                )
            ]
    for report in reports:
        typer.echo(report.summary())
    errors = sum(r.errors for r in reports)
    holes = sum(max(0, r.total - r.done_total) for r in reports)
    if errors or holes:
        what = f"{errors} episodes raised" if errors else f"{holes} episodes are recorded as errors"
        typer.echo(
            f"{what}; their tracebacks are in the ledger and sweep.log (rerun with --retry-errors)",
            err=True,
        )
        raise typer.Exit(EXIT_EPISODE_ERRORS)
