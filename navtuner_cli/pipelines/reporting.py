"""Publishing a report: draw it into a hidden staging folder beside its destination,
then move its files into place once all of them are written, so an interrupted or
failed report leaves the previous one as it was."""

from __future__ import annotations

import os
import shutil
from pathlib import Path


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
