"""Help texts print as written: rich takes `[maze]` or `[dots per inch]` for markup
unless the texts are escaped."""

from __future__ import annotations

import re

from cli_run import run_cli as _run  # noqa: E402


def _help_texts(command, path=()):
    """(command path, help text as written) of every command and parameter under `command`."""
    for obj in (command, *command.params):
        for text in (getattr(obj, "help", None), getattr(obj, "epilog", None)):
            if text:
                yield path, text.replace("\\[", "[")  # as written, before rich's escaping
    for name, sub in getattr(command, "commands", {}).items():
        yield from _help_texts(sub, (*path, name))


def test_tune_static_help_keeps_the_brackets_of_its_example(capsys):
    code, out, _ = _run(["tune-static", "--help"], capsys)
    assert code == 0 and "static.worlds=[maze]" in out and "static.levels=[1.0]" in out


def test_every_help_text_keeps_its_brackets(capsys):
    import typer.main

    from navtuner_cli.cli import app

    wanted: dict[tuple[str, ...], set[str]] = {}
    for path, text in _help_texts(typer.main.get_command(app)):
        wanted.setdefault(path, set()).update(re.findall(r"\[[^\[\]]*\]", " ".join(text.split())))
    wanted = {p: w for p, w in wanted.items() if w}
    assert ("world", "render") in wanted and ("tune-static",) in wanted  # [dots per inch], [maze]
    for path, brackets in wanted.items():
        code, out, _ = _run([*path, "--help"], capsys)
        # the help as one line: rich's panel borders and line breaks out
        flat = " ".join(out.replace("│", " ").split())
        assert code == 0 and all(b in flat for b in brackets), (path, brackets - {b for b in brackets if b in flat})
