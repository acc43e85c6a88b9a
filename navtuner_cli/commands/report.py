"""`navtuner report`: regenerate the study's tables and figures from run ledgers.

The report is drawn into a hidden folder beside its destination and its files are
moved into place only once all of them are written, so an interrupted or failed
report leaves the previous one as it was.
"""

from __future__ import annotations

import os
import shutil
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


def write_report(run_dirs, out: Path | None, formats, quiet: bool = False):
    """Draw the report of `run_dirs` into `out` (default: report/ in the first run
    directory) through a hidden staging folder, moved into place once complete;
    returns (Report, destination)."""
    from rich.console import Console

    from analysis import report as report_mod
    from navtuner_cli.experiment.sweep import first_missing

    console = Console(stderr=True, quiet=quiet)
    dest = Path(out) if out is not None else report_mod.default_out(run_dirs)
    stage = dest.parent / f".{dest.name}.partial-{os.getpid()}"
    made = first_missing(dest.parent)
    try:
        with console.status("reading ledgers") as status:
            rep = report_mod.build(run_dirs, stage, formats, progress=status.update)
        _publish(stage, dest)
    except BaseException:
        if made is not None:
            shutil.rmtree(made, ignore_errors=True)
        raise
    finally:
        shutil.rmtree(stage, ignore_errors=True)
    return rep, dest


def _publish(stage: Path, dest: Path) -> None:
    """Move every file drawn in `stage` to the same place under `dest` (each move is
    atomic); other files already in `dest` stay."""
    for src in sorted(p for p in stage.rglob("*") if p.is_file()):
        target = dest / src.relative_to(stage)
        target.parent.mkdir(parents=True, exist_ok=True)
        os.replace(src, target)


def register(app: typer.Typer) -> None:
    app.command("report", no_args_is_help=True)(report)
