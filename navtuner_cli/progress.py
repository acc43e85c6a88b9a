"""Progress of long commands on stderr: a rich bar on a terminal, otherwise a line
every `NAVTUNER_PROGRESS_EVERY` seconds (default 30), so a nohup or SLURM log shows
how far a job is before it ends."""

from __future__ import annotations

import os
import sys
import time
from collections.abc import Callable

LINE_EVERY = 30.0  # seconds between progress lines off a terminal


def progress_bar(label: str, total: int, quiet: bool, fields: dict[str, str], eta: bool = True):
    """A started progress display with one task and a column per extra field
    (`fields` maps a field name to its caption), as (progress, task); (None, None)
    when quiet or when there is nothing to do. On a terminal it is a rich Progress;
    otherwise a `LineProgress` with the same `update` / `stop` / `console.print`."""
    if quiet or total <= 0:
        return None, None
    from rich.console import Console

    console = Console(file=sys.stderr)
    if not console.is_terminal:
        every = _line_every()
        if every <= 0:
            return None, None
        return LineProgress(label, total, fields, eta=eta, every=every), 0
    from rich.progress import (
        BarColumn,
        MofNCompleteColumn,
        Progress,
        TextColumn,
        TimeElapsedColumn,
        TimeRemainingColumn,
    )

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


def _line_every() -> float:
    raw = os.environ.get("NAVTUNER_PROGRESS_EVERY", "")
    try:
        return float(raw) if raw.strip() else LINE_EVERY
    except ValueError:
        return LINE_EVERY


class _Console:
    def __init__(self, write: Callable[[str], None]):
        self._write = write

    def print(self, text: str) -> None:
        self._write(str(text))


class LineProgress:
    """One line per `every` seconds of work: `label: done/total (pct) fields, rate, ETA`.
    The first line comes `every` seconds after the start, so a short command prints
    nothing; once a line was printed, `stop` prints the final state too."""

    def __init__(self, label: str, total: int, fields: dict[str, str], *, eta: bool = True,
                 every: float = LINE_EVERY, clock: Callable[[], float] = time.monotonic,
                 write: Callable[[str], None] | None = None):  # fmt: skip
        self.label, self.total, self.captions, self.eta, self.every = label, total, fields, eta, every
        self._clock = clock
        self._write = write or (lambda line: print(line, file=sys.stderr, flush=True))
        self.console = _Console(self._write)
        self.completed = 0
        self.values = dict.fromkeys(fields, "-")
        self._t0 = clock()
        self._last = self._t0
        self._shown: int | None = None  # the count last printed; None: nothing printed yet

    def update(self, task=None, *, advance: float = 0, completed: float | None = None, **fields):
        self.completed = int(completed) if completed is not None else self.completed + int(advance)
        self.values.update({k: v for k, v in fields.items() if k in self.values})
        now = self._clock()
        if now - self._last >= self.every:
            self._emit(now)

    def stop(self) -> None:
        if self._shown is not None and self._shown != self.completed:
            self._emit(self._clock())

    def line(self, now: float) -> str:
        elapsed = max(now - self._t0, 0.0)
        pct = 100.0 * self.completed / self.total if self.total else 100.0
        parts = [f"{self.label}: {self.completed}/{self.total} ({pct:.0f} %)"]
        parts += [f"{cap} {self.values[name]}" for name, cap in self.captions.items()]
        parts.append(f"{_clock_text(elapsed)} elapsed")
        if self.completed > 0 and elapsed > 0:
            rate = self.completed / elapsed
            parts.append(f"{rate:.3g}/s")
            if self.eta and self.completed < self.total:
                parts.append(f"ETA {_clock_text((self.total - self.completed) / rate)}")
        return ", ".join(parts)

    def _emit(self, now: float) -> None:
        self._write(self.line(now))
        self._last = now
        self._shown = self.completed


def _clock_text(seconds: float) -> str:
    s = int(round(seconds))
    h, rem = divmod(s, 3600)
    m, s = divmod(rem, 60)
    return f"{h}:{m:02d}:{s:02d}"
