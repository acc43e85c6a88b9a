"""`navtuner report`: regenerate the study's tables and figures from run ledgers
(the job: `navtuner_cli.pipelines.reporting`).

The report is drawn into a hidden folder beside its destination and its files are
moved into place only once all of them are written, so an interrupted or failed
report leaves the previous one as it was.
"""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer


def report(
    run_dirs: Annotated[
        list[Path],
        typer.Argument(
            help="Run directories (or ledger files); ledgers are found recursively.",
            metavar="RUN_DIR",
            show_default=False,
        ),
    ],
    out: Annotated[
        Path | None,
        typer.Option(
            "--out", "-o", help="Output folder (default: report/ in the first run directory)."
        ),
    ] = None,
    formats: Annotated[
        str,
        typer.Option("--format", "-f", help="Figure formats, comma-separated: png, pdf, svg."),
    ] = "png",
) -> None:
    """Write every table and figure the runs' data allows, with index.md and index.html."""
    from analysis import report as report_mod
    from navtuner_cli.commands import resumable
    from navtuner_cli.pipelines.reporting import write_report

    fmts = report_mod.parse_formats(formats)
    with resumable("no report file was changed; `{command}` draws the report"):
        rep, dest = write_report(run_dirs, out, fmts)
    figs = sum(1 for item in rep.items if item.figure)
    typer.echo(
        f"report: {dest / 'index.html'} ({rep.episodes} episodes, {rep.errors} errors, "
        f"{figs} figures, {len(rep.files)} files)"
    )
    for note in rep.notes:
        typer.echo(f"note: {note}")


def register(app: typer.Typer) -> None:
    app.command("report", no_args_is_help=True)(report)
