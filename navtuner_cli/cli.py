"""The `navtuner` command line: wires sub-commands, holds no logic.

Heavy libraries (torch, pybullet, matplotlib) are imported inside the commands
that need them, so `navtuner --help` stays fast.
"""

from __future__ import annotations

import importlib
import sys
from typing import Annotated

import typer
from typer.core import TyperGroup

from navtuner_cli import __version__
from navtuner_cli.commands import set_argv
from navtuner_cli.errors import Interrupted, NavTunerError


class _Group(TyperGroup):
    """Root group: a user error anywhere below is one line on stderr and exit code 2;
    Ctrl-C is one line and exit code 130 (commands say how to resume: `commands.resumable`).
    Every help text below it keeps its brackets (`keep_brackets`)."""

    def __init__(self, *a, **kw):
        super().__init__(*a, **kw)
        keep_brackets(self)

    def main(self, args=None, *a, **kw):
        self._argv = list(sys.argv[1:] if args is None else args)
        return super().main(args, *a, **kw)

    def invoke(self, ctx):
        # Kept for the resume hints (`commands.command_line`): typer's context is its own.
        set_argv(getattr(self, "_argv", sys.argv[1:]))
        try:
            return super().invoke(ctx)
        except NavTunerError as exc:
            typer.echo(f"{exc.label}: {exc}", err=True)
            raise typer.Exit(exc.exit_code) from None
        except KeyboardInterrupt:
            typer.echo("interrupted", err=True)
            raise typer.Exit(Interrupted.exit_code) from None


def keep_brackets(command) -> None:
    """Escape the help texts of `command` and of every command below it, so that rich
    prints `static.worlds=[maze]` or `[dots per inch]` as written instead of taking the
    brackets for markup and dropping them."""
    from rich.markup import escape

    for obj in (command, *command.params):
        for attr in ("help", "short_help", "epilog"):
            text = getattr(obj, attr, None)
            if isinstance(text, str):
                setattr(obj, attr, escape(text))
    for sub in getattr(command, "commands", {}).values():
        keep_brackets(sub)


app = typer.Typer(
    cls=_Group,
    name="navtuner",
    help="NavTuner: learn to tune a hierarchical navigation stack online, in simulation.",
    no_args_is_help=True,
    pretty_exceptions_enable=False,
    context_settings={"help_option_names": ["-h", "--help"]},
)

# Sub-command modules under navtuner_cli.commands; each defines register(app).
COMMANDS = (
    "world",
    "run",
    "replay",
    "sweep",
    "collect",
    "tune_static",
    "train",
    "mode_preset",
    "library",
    "report",
    "reproduce",
    "ship",
    "bench",
    "config",
)


def _version(value: bool) -> None:
    if value:
        typer.echo(f"navtuner {__version__}")
        raise typer.Exit()


@app.callback()
def _root(
    version: Annotated[
        bool,
        typer.Option(
            "--version", callback=_version, is_eager=True, help="Print the version and exit."
        ),
    ] = False,
) -> None:
    """NavTuner: learn to tune a hierarchical navigation stack online, in simulation."""


for _name in COMMANDS:
    importlib.import_module(f"navtuner_cli.commands.{_name}").register(app)


def main(argv: list[str] | None = None) -> None:
    try:
        app(args=argv, prog_name="navtuner", standalone_mode=True)
    except NavTunerError as exc:
        typer.echo(f"{exc.label}: {exc}", err=True)
        sys.exit(exc.exit_code)
