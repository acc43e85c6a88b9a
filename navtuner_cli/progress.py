"""Progress bars for long commands: rich on stderr, only on a terminal."""

from __future__ import annotations

import sys


def progress_bar(label: str, total: int, quiet: bool, fields: dict[str, str], eta: bool = True):
    """A started rich Progress with one task and a column per extra field
    (`fields` maps a field name to its column caption), or (None, None) when
    quiet, when there is nothing to do, or when stderr is not a terminal."""
    if quiet or total <= 0:
        return None, None
    from rich.console import Console
    from rich.progress import (
        BarColumn,
        MofNCompleteColumn,
        Progress,
        TextColumn,
        TimeElapsedColumn,
        TimeRemainingColumn,
    )

    console = Console(file=sys.stderr)
    if not console.is_terminal:
        return None, None
    columns = [TextColumn("[bold]{task.description}"), BarColumn(), MofNCompleteColumn()]
    columns += [
        TextColumn(f"{caption} {{task.fields[{name}]}}") for name, caption in fields.items()
    ]
    columns.append(TimeElapsedColumn())
    if eta:
        columns += [TextColumn("ETA"), TimeRemainingColumn()]
    progress = Progress(*columns, console=console)
    task = progress.add_task(label, total=total, **dict.fromkeys(fields, "-"))
    progress.start()
    return progress, task
