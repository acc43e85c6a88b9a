"""The run ledger: one SQLite file per run directory, one row per finished episode.

Why SQLite: it is in the standard library, a committed transaction is atomic
and durable under `kill -9` (WAL journal), and the UNIQUE primary key on the
spec hash makes a duplicate record impossible, even when several Hydra
multirun jobs append to the same ledger at once. Parquet parts would need a
manifest and a compaction step to give the same guarantees.
"""

from __future__ import annotations

import functools
import json
import socket
import sqlite3
import time
from collections.abc import Iterator
from pathlib import Path

from navtuner_cli.errors import NavTunerError
from navtuner_cli.runfolder import LEDGER_NAME  # noqa: F401 - re-exported

_SCHEMA = """
CREATE TABLE IF NOT EXISTS episodes (
    key TEXT PRIMARY KEY,
    status TEXT NOT NULL CHECK (status IN ('done', 'error')),
    axes TEXT NOT NULL,
    spec TEXT NOT NULL,
    result TEXT,
    error TEXT,
    finished_at REAL NOT NULL,
    host TEXT
);
CREATE TABLE IF NOT EXISTS meta (key TEXT PRIMARY KEY, value TEXT NOT NULL);
"""
_COLUMNS = {"key", "status", "axes", "spec", "result", "error", "finished_at", "host"}


def _unreadable(method):
    """A damaged file or record met while reading is a one-line NavTunerError."""

    @functools.wraps(method)
    def wrapper(self, *args, **kwargs):
        try:
            return method(self, *args, **kwargs)
        except (sqlite3.DatabaseError, ValueError, TypeError) as exc:
            raise NavTunerError(f"unreadable ledger {self.path}: {_first_line(exc)}") from None

    return wrapper


def _first_line(exc: BaseException) -> str:
    text = str(exc).strip()
    return f"{type(exc).__name__}: {text.splitlines()[0][:200]}" if text else type(exc).__name__


class Ledger:
    """Append-mostly store of episode records keyed by the spec hash."""

    def __init__(self, path: Path | str, create: bool = True):
        path = Path(path)
        if path.is_dir():
            path = path / LEDGER_NAME
        if not create and not path.is_file():
            raise NavTunerError(f"no ledger at {path}")
        self.path = path
        try:
            self._db = sqlite3.connect(str(path), timeout=60.0, isolation_level=None)
            self._db.execute("PRAGMA busy_timeout=60000")
            if create:
                self._db.execute("PRAGMA journal_mode=WAL")
                self._db.execute("PRAGMA synchronous=NORMAL")
                self._db.executescript(_SCHEMA)
            else:  # only read: the file is left exactly as it is
                # A truncated or overwritten file can open and still have lost pages.
                check = self._db.execute("PRAGMA quick_check").fetchone()[0]
                if check != "ok":
                    raise sqlite3.DatabaseError(f"damaged file ({check})")
                self._db.execute("SELECT count(*) FROM episodes").fetchone()
            columns = {row[1] for row in self._db.execute("PRAGMA table_info(episodes)")}
        except sqlite3.DatabaseError as exc:
            self.close()
            raise NavTunerError(f"unreadable ledger {path}: {exc}") from None
        if not _COLUMNS <= columns:
            self.close()
            raise NavTunerError(
                f"{path} is not a NavTuner ledger of this version: its episodes table lacks "
                f"{', '.join(sorted(_COLUMNS - columns))}"
            )

    def close(self) -> None:
        if getattr(self, "_db", None) is not None:
            self._db.close()
            self._db = None

    def __enter__(self) -> Ledger:
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    # --- writing -------------------------------------------------------------
    def record(
        self,
        key: str,
        axes: dict,
        spec: dict,
        result: dict | None = None,
        error: str | None = None,
    ) -> None:
        """Record one finished episode atomically (replacing an earlier error)."""
        status = "done" if error is None else "error"
        row = (
            key,
            status,
            json.dumps(axes, sort_keys=True, default=str),
            json.dumps(spec, sort_keys=True, default=str),
            None if result is None else json.dumps(result, default=_json_default),
            error,
            time.time(),
            socket.gethostname(),
        )
        with self._db:  # one transaction: the row is there whole or not at all
            self._db.execute("BEGIN IMMEDIATE")
            self._db.execute(
                "INSERT INTO episodes (key, status, axes, spec, result, error, finished_at, host)"
                " VALUES (?, ?, ?, ?, ?, ?, ?, ?)"
                " ON CONFLICT(key) DO UPDATE SET status=excluded.status, axes=excluded.axes,"
                " spec=excluded.spec, result=excluded.result, error=excluded.error,"
                " finished_at=excluded.finished_at, host=excluded.host"
                " WHERE episodes.status = 'error'",
                row,
            )

    def set_meta(self, key: str, value) -> None:
        with self._db:
            self._db.execute(
                "INSERT OR REPLACE INTO meta (key, value) VALUES (?, ?)",
                (key, json.dumps(value, sort_keys=True, default=str)),
            )

    # --- reading -------------------------------------------------------------
    @_unreadable
    def get_meta(self, key: str, default=None):
        row = self._db.execute("SELECT value FROM meta WHERE key = ?", (key,)).fetchone()
        return default if row is None else json.loads(row[0])

    @_unreadable
    def keys(self, status: str | None = None) -> set[str]:
        if status is None:
            rows = self._db.execute("SELECT key FROM episodes")
        else:
            rows = self._db.execute("SELECT key FROM episodes WHERE status = ?", (status,))
        return {r[0] for r in rows}

    def count(self, status: str | None = None) -> int:
        return len(self.keys(status))

    @_unreadable
    def outcome_counts(self) -> dict[str, int]:
        """{outcome: count} over done records, read inside SQLite (paths are never parsed)."""
        try:
            rows = self._db.execute(
                "SELECT json_extract(result, '$.outcome'), count(*) FROM episodes"
                " WHERE status = 'done' GROUP BY 1"
            ).fetchall()
        except sqlite3.OperationalError:  # an SQLite built without the JSON functions
            counts: dict[str, int] = {}
            for rec in self.records():
                if rec["status"] == "done":
                    outcome = str((rec["result"] or {}).get("outcome"))
                    counts[outcome] = counts.get(outcome, 0) + 1
            return counts
        return {str(outcome): n for outcome, n in rows}

    def outcomes(self, keys) -> dict[str, tuple[str, str | None, float | None]]:
        """{key: (status, outcome, spl)} for those of `keys` recorded, read inside SQLite."""
        keys = list(dict.fromkeys(keys))
        out: dict[str, tuple[str, str | None, float | None]] = {}
        for i in range(0, len(keys), 500):  # stay under SQLite's bound-parameter limit
            chunk = keys[i : i + 500]
            marks = ",".join("?" * len(chunk))
            try:
                rows = self._db.execute(
                    "SELECT key, status, json_extract(result, '$.outcome'),"
                    f" json_extract(result, '$.spl') FROM episodes WHERE key IN ({marks})",
                    chunk,
                ).fetchall()
            except sqlite3.OperationalError:  # an SQLite built without the JSON functions
                rows = []
                for key, status, result in self._db.execute(
                    f"SELECT key, status, result FROM episodes WHERE key IN ({marks})", chunk
                ):
                    res = json.loads(result) if result else {}
                    rows.append((key, status, res.get("outcome"), res.get("spl")))
            for key, status, outcome, spl in rows:
                out[key] = (status, outcome, None if spl is None else float(spl))
        return out

    def records(self) -> Iterator[dict]:
        """Every record as {key, status, axes, spec, result, error, finished_at, host}."""
        try:
            yield from self._records()
        except (sqlite3.DatabaseError, ValueError, TypeError) as exc:
            raise NavTunerError(f"unreadable ledger {self.path}: {_first_line(exc)}") from None

    def _records(self) -> Iterator[dict]:
        rows = self._db.execute(
            "SELECT key, status, axes, spec, result, error, finished_at, host"
            " FROM episodes ORDER BY finished_at, key"
        )
        for row in rows:
            yield decode_record(row)


def decode_record(row) -> dict:
    """One row of the episodes table, selected as (key, status, axes, spec, result,
    error, finished_at, host), as the record `Ledger.records` yields: axes, spec and
    result decoded from JSON (result None when the episode has none)."""
    key, status, axes, spec, result, error, finished_at, host = row
    return {
        "key": key,
        "status": status,
        "axes": json.loads(axes),
        "spec": json.loads(spec),
        "result": None if result is None else json.loads(result),
        "error": error,
        "finished_at": finished_at,
        "host": host,
    }


def _json_default(obj):
    import numpy as np

    if isinstance(obj, np.generic):
        return obj.item()
    if isinstance(obj, np.ndarray):
        return obj.tolist()
    return str(obj)
