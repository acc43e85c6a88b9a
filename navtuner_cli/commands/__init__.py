"""One module per sub-command; each exposes `register(app)`."""

from __future__ import annotations

import shlex
from collections.abc import Iterator
from contextlib import contextmanager

from navtuner_cli.errors import Interrupted

_ARGV: list[str] | None = None  # the arguments of the command being run (set by the CLI group)


def set_argv(argv: list[str]) -> None:
    global _ARGV
    _ARGV = list(argv)


def command_line() -> str:
    """The command being run, as the user could type it again."""
    import sys

    return shlex.join(["navtuner", *(sys.argv[1:] if _ARGV is None else _ARGV)])


@contextmanager
def resumable(how: str) -> Iterator[None]:
    """Ctrl-C inside becomes `Interrupted`: one line, `how` with `{command}` replaced by
    the command line, and exit code 130. Workers are stopped by the code being
    interrupted (executors, pools) as the KeyboardInterrupt unwinds it."""
    try:
        yield
    except KeyboardInterrupt:
        raise Interrupted(how.format(command=command_line())) from None
