"""Progress off a terminal: a line every so many seconds, for logs."""

from __future__ import annotations

from navtuner_cli import progress
from navtuner_cli.progress import LineProgress


class Clock:
    def __init__(self):
        self.t = 100.0

    def __call__(self):
        return self.t


def _bar(clock, lines, **kw):
    return LineProgress("sweep s", 40, {"sr": "SR", "errors": "errors"}, every=30.0,
                        clock=clock, write=lines.append, **kw)  # fmt: skip


def test_a_line_every_interval_with_counts_fields_rate_and_eta():
    clock, lines = Clock(), []
    bar = _bar(clock, lines)
    clock.t += 10
    bar.update(0, advance=5, sr="80%", errors=0)
    assert lines == []  # a short command prints nothing
    clock.t += 20  # 30 s after the start
    bar.update(0, advance=5, sr="70%", errors=1)
    assert lines == ["sweep s: 10/40 (25 %), SR 70%, errors 1, 0:00:30 elapsed, 0.333/s, ETA 0:01:30"]
    clock.t += 29
    bar.update(0, advance=1)
    assert len(lines) == 1
    clock.t += 1
    bar.update(0, completed=20)
    assert lines[-1].startswith("sweep s: 20/40 (50 %), SR 70%, errors 1, 0:01:00 elapsed")
    bar.update(0, completed=40)
    bar.stop()  # the final state, once something was printed
    assert lines[-1] == "sweep s: 40/40 (100 %), SR 70%, errors 1, 0:01:00 elapsed, 0.667/s"
    bar.stop()
    assert len(lines) == 3


def test_stop_prints_nothing_when_nothing_was_printed_and_console_print_writes_a_line():
    clock, lines = Clock(), []
    bar = _bar(clock, lines)
    bar.update(0, advance=40)
    bar.stop()
    assert lines == []
    bar.console.print("compiling the kernels")
    assert lines == ["compiling the kernels"]


def test_off_a_terminal_the_bar_is_a_line_progress_and_can_be_switched_off(monkeypatch):
    p, task = progress.progress_bar("x", 3, False, {})  # pytest's stderr is no terminal
    assert isinstance(p, LineProgress) and p.every == progress.LINE_EVERY
    monkeypatch.setenv("NAVTUNER_PROGRESS_EVERY", "5")
    assert progress.progress_bar("x", 3, False, {})[0].every == 5.0
    monkeypatch.setenv("NAVTUNER_PROGRESS_EVERY", "0")
    assert progress.progress_bar("x", 3, False, {}) == (None, None)
    assert progress.progress_bar("x", 3, True, {}) == (None, None)
    assert progress.progress_bar("x", 0, False, {}) == (None, None)
