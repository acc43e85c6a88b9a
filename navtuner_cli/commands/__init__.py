"""One module per sub-command; each exposes `register(app)`."""

from __future__ import annotations

import shlex
from collections.abc import Callable, Iterable, Iterator
from contextlib import contextmanager

import typer

from navtuner_cli.errors import Interrupted

_ARGV: list[str] | None = None  # the arguments of the command being run (set by the CLI group)


def set_argv(argv: list[str]) -> None:
    global _ARGV
    _ARGV = list(argv)


def command_line() -> str:
    """The command being run, as the user could type it again."""
    import sys

    return shlex.join(["navtuner", *(sys.argv[1:] if _ARGV is None else _ARGV)])


def recorded_command(
    command: str, flags: Iterable[str | tuple[str, bool]] = (), overrides: Iterable[str] = ()
) -> str:
    """The command as a run records it (meta.json, static_best.json): `navtuner`, the
    sub-command, its options in the order and spelling given here, then the overrides.

    Unlike `command_line()` (what was typed, for the resume hints), this is the same
    however the options were typed (-q or --quiet, before or after the overrides).
    Each flag is a string, kept as it is ("--scale=quick"), or a (flag, on) pair of a
    switch, kept only when on."""
    kept = [f if isinstance(f, str) else f[0] for f in flags if isinstance(f, str) or f[1]]
    return shlex.join(["navtuner", command, *kept, *overrides])


@contextmanager
def resumable(how: str) -> Iterator[None]:
    """Ctrl-C inside becomes `Interrupted`: one line, `how` with `{command}` replaced by
    the command line, and exit code 130. Workers are stopped by the code being
    interrupted (executors, pools) as the KeyboardInterrupt unwinds it."""
    try:
        yield
    except KeyboardInterrupt:
        raise Interrupted(how.format(command=command_line())) from None


def tuner_note(quiet: bool = False) -> Callable[[str], None]:
    """Where a command says which file each tuner reads and where it came from
    (`tuners.lookup.Found.line`): on stderr, so stdout (--json) stays the result; each
    line once per command; nothing when `quiet` (the commands whose --quiet promises
    only their summary lines)."""
    import sys

    seen: set[str] = set()

    def note(line: str) -> None:
        if quiet or line in seen:
            return
        seen.add(line)
        print(line, file=sys.stderr, flush=True)

    return note


def complete_override(ctx: typer.Context, incomplete: str) -> list[tuple[str, str]]:
    """Shell completion of a Hydra override argument: group presets (`tuner=dqn_7d`),
    dotted keys (`tuner.dqn.rollouts=`) and a key's choices (`config.override_completions`).

    Bash splits a word at "=" (COMP_WORDBREAKS): there the overrides typed so far end
    with the key and "=", the word being completed is the value alone, and so are the
    completions."""
    from navtuner_cli.config import override_completions

    before = list(ctx.params.get("overrides") or [])
    if len(before) >= 2 and before[-1] == "=":
        done = f"{before[-2]}="
        return [(c[len(done) :], h) for c, h in override_completions(done + incomplete)]
    return override_completions(incomplete)


def complete_key(incomplete: str) -> list[tuple[str, str]]:
    """Shell completion of a config key: `tuner.`, then `tuner.dqn.rollouts`."""
    from navtuner_cli.config import key_completions

    return key_completions(incomplete)


def overrides_argument(example: str):
    """The Hydra-overrides argument of a sub-command group's commands: its help shows
    `example`, and the shell completes presets and keys."""
    from typing import Annotated

    import typer

    return Annotated[
        list[str] | None,
        typer.Argument(
            help=f"Hydra overrides, e.g. {example}",
            show_default=False,
            autocompletion=complete_override,
        ),
    ]
