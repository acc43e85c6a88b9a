"""`navtuner report`: regenerate the study's tables and figures from run ledgers."""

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
    from rich.console import Console

    from analysis import report as report_mod

    console = Console(stderr=True)
    fmts = report_mod.parse_formats(formats)
    with console.status("reading ledgers") as status:
        rep = report_mod.build(run_dirs, out, fmts, progress=lambda msg: status.update(msg))
    figs = sum(1 for item in rep.items if item.figure)
    typer.echo(
        f"report: {rep.out / 'index.html'} ({rep.episodes} episodes, {rep.errors} errors, "
        f"{figs} figures, {len(rep.files)} files)"
    )
    for note in rep.notes:
        typer.echo(f"note: {note}")


def register(app: typer.Typer) -> None:
    app.command("report", no_args_is_help=True)(report)
