"""Reading and writing the policy layer's JSON files (best_values.json,
static_best.json, library.json): one line naming the file when it is missing,
unreadable or invalid, and atomic writes, so a reader never sees half a file."""

from __future__ import annotations

import json
from collections.abc import Callable
from pathlib import Path

from navtuner_cli import atomic
from navtuner_cli.errors import NavTunerError

Validate = Callable[[object, str], dict]


def read(path: Path | str, what: str, validate: Validate) -> dict:
    """The table in `path` (a `what`, e.g. "static_best.json"), checked by `validate`."""
    path = Path(path)
    if not path.is_file():
        raise NavTunerError(f"no {what} at {path}")
    try:
        table = json.loads(path.read_text())
    except (OSError, UnicodeDecodeError, json.JSONDecodeError) as exc:
        raise NavTunerError(f"unreadable {what} {path}: {exc}") from None
    return validate(table, str(path))


def write(path: Path | str, table: dict, validate: Validate) -> Path:
    """Check `table` with `validate`, then write it as indented JSON; the path written."""
    path = Path(path)
    validate(table, str(path))
    path.parent.mkdir(parents=True, exist_ok=True)
    return atomic.write_json(path, table, indent=2)
