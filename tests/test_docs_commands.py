"""Every `navtuner` command in the README and docs/ still parses: its sub-command
exists, its options are the command's own (checked by click without running it),
and its Hydra overrides compose against the config tree (a key that moved or a
preset that was renamed fails here). Commands with placeholders (HOST, PATH, ...)
are checked for their sub-command and options only."""

from __future__ import annotations

import re
import shlex
from pathlib import Path

import pytest
import typer

from navtuner_cli.cli import app

ROOT = Path(__file__).resolve().parents[1]
PAGES = [ROOT / "README.md", *sorted((ROOT / "docs").rglob("*.md"))]
PAGES = [p for p in PAGES if "results" not in p.relative_to(ROOT).parts]  # generated reports
PLACEHOLDER = re.compile(r"HOST|PATH|NAME|\.\.\.|<|\bN\b|\bK\b|SECONDS|UNITS|RUN_DIR|STUDY|DIR\b")


def _blocks(text: str) -> list[str]:
    return re.findall(r"```(?:bash|sh|console)?\n(.*?)```", text, flags=re.S)


def _commands(page: Path) -> list[tuple[str, str]]:
    """(where, command line) of every `navtuner ...` in the page's shell blocks;
    `&&` chains split, trailing comments dropped, continuations joined."""
    out = []
    for block in _blocks(page.read_text()):
        text = block.replace("\\\n", " ")
        for line in text.splitlines():
            line = line.strip()
            for part in re.split(r"\s*&&\s*|\s*;\s*", line):
                part = part.strip()
                if part.startswith("navtuner ") or part == "navtuner":
                    out.append((f"{page.relative_to(ROOT)}: {part[:60]}", part))
    return out


CASES = [c for p in PAGES for c in _commands(p)]


def _strip_comment(line: str) -> list[str]:
    lexer = shlex.shlex(line, posix=True, punctuation_chars=False)
    lexer.whitespace_split = True
    lexer.commenters = "#"
    return list(lexer)


def test_the_pages_hold_commands_to_check():
    assert len(CASES) >= 40  # README and docs/ are full of examples
    assert any(where.startswith("README.md") for where, _ in CASES)


@pytest.mark.parametrize("where,line", CASES, ids=[w for w, _ in CASES])
def test_a_documented_command_parses(where, line):
    from navtuner_cli.config import compose

    argv = _strip_comment(line)[1:]
    group = typer.main.get_command(app)
    cmd, path = group, []

    def is_group(c) -> bool:  # typer carries its own click: tell groups by what they do
        return hasattr(c, "list_commands")

    while is_group(cmd) and argv and not argv[0].startswith("-"):
        name = argv.pop(0)
        sub = cmd.get_command(cmd.make_context("navtuner", [], resilient_parsing=True), name)
        assert sub is not None, f"{where}: no command {' '.join([*path, name])}"
        cmd, path = sub, [*path, name]
    if "--help" in argv or "-h" in argv or is_group(cmd):
        return
    try:
        ctx = cmd.make_context(" ".join(["navtuner", *path]), list(argv), resilient_parsing=False)
    except Exception as exc:  # the parser's usage error: an unknown option, a bad value
        if not hasattr(exc, "format_message"):
            raise
        pytest.fail(f"{where}: {exc.format_message()}")
    if PLACEHOLDER.search(line):
        return
    overrides = [a for a in (ctx.params.get("overrides") or []) if "=" in a]
    overrides = [o for o in overrides if not o.startswith(("hydra/", "hydra.", "-m"))]
    if ctx.params.get("multirun") or "-m" in argv:
        overrides = [o.split(",")[0] if "={" not in o and "=[" not in o else o for o in overrides]
    if overrides:
        compose(overrides)  # a moved key or a renamed preset raises here
