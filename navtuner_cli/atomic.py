"""Whole-or-nothing file writes: a reader sees the previous file or the new one,
never half of one.

Everything is written to a temporary file in the target's own folder (so the
final `os.replace` is an atomic rename on the same file system), named
`.<name>.<random>.tmp...` so that readers globbing for `*.csv`, `*.json`, ...
skip it. On success the temporary file replaces the target; on any exception,
KeyboardInterrupt included, it is removed and the target keeps its previous
content.

The temporary file is created the way `open(path, "w")` creates a file, so it
gets mode 0o666 less the umask (0o644 under the usual umask 022); `perms` sets
another mode explicitly before the rename. `fsync=True` flushes the data to disk
before the rename, for files that must survive a power loss whole.

`atomic_write` yields an open file; `atomic_path` yields a temporary *path*, for
writers that open the file themselves (sqlite, `np.savez`, `DataFrame.to_csv`,
matplotlib's `savefig`, `shutil.copyfile`, a video encoder). Its name ends with
the target's suffix (or `suffix`), since some writers pick the format from it or
append their own unless it is there (`np.savez` adds `.npz`).

Standard library only: the package imports this at start-up (`_kernel_cache`).
"""

from __future__ import annotations

import contextlib
import json
import os
from collections.abc import Iterator
from pathlib import Path
from typing import IO, Any

__all__ = ["atomic_path", "atomic_write", "write_bytes", "write_json", "write_text"]


def _reserve(path: Path, suffix: str) -> tuple[int, Path]:
    """Create a new, empty temporary file beside `path`: (fd, its path)."""
    flags = os.O_WRONLY | os.O_CREAT | os.O_EXCL | getattr(os, "O_BINARY", 0)
    for _ in range(100):
        tmp = path.with_name(f".{path.name}.{os.urandom(4).hex()}.tmp{suffix}")
        try:
            return os.open(tmp, flags, 0o666), tmp  # the umask applies, as for open()
        except FileExistsError:
            continue
    raise FileExistsError(f"no free temporary name beside {path}")


def _finish(tmp: Path, path: Path, perms: int | None) -> None:
    if perms is not None:
        os.chmod(tmp, perms)
    os.replace(tmp, path)


@contextlib.contextmanager
def atomic_path(
    path: Path | str, suffix: str | None = None, perms: int | None = None
) -> Iterator[Path]:
    """A temporary path beside `path` (already created, empty) that replaces `path`
    when the block ends without an exception; removed otherwise. Its name ends with
    `suffix` (default: the suffix of `path`)."""
    path = Path(path)
    fd, tmp = _reserve(path, path.suffix if suffix is None else suffix)
    os.close(fd)
    try:
        yield tmp
        _finish(tmp, path, perms)
    except BaseException:
        tmp.unlink(missing_ok=True)
        raise


@contextlib.contextmanager
def atomic_write(
    path: Path | str,
    mode: str = "w",
    newline: str | None = None,
    *,
    encoding: str | None = None,
    perms: int | None = None,
    fsync: bool = False,
) -> Iterator[IO[Any]]:
    """An open file ("w" text or "wb" binary) on a temporary file beside `path`,
    which replaces `path` when the block ends without an exception."""
    if mode not in ("w", "wb"):
        raise ValueError(f"atomic_write writes 'w' or 'wb', not {mode!r}")
    path = Path(path)
    fd, tmp = _reserve(path, "")
    try:
        try:
            if mode == "wb":
                fh = os.fdopen(fd, "wb")
            else:
                fh = os.fdopen(fd, "w", newline=newline, encoding=encoding)
        except BaseException:
            os.close(fd)
            raise
        with fh:
            yield fh
            if fsync:
                fh.flush()
                os.fsync(fh.fileno())
        _finish(tmp, path, perms)
    except BaseException:
        tmp.unlink(missing_ok=True)
        raise


def write_text(path: Path | str, text: str, **kwargs) -> Path:
    """Write `text` to `path` atomically (keywords as for `atomic_write`)."""
    with atomic_write(path, "w", **kwargs) as fh:
        fh.write(text)
    return Path(path)


def write_bytes(path: Path | str, data: bytes, **kwargs) -> Path:
    """Write `data` to `path` atomically (keywords as for `atomic_write`)."""
    with atomic_write(path, "wb", **kwargs) as fh:
        fh.write(data)
    return Path(path)


def write_json(path: Path | str, obj: Any, **json_kwargs) -> Path:
    """Write `json.dumps(obj, **json_kwargs)` and a newline to `path` atomically."""
    return write_text(path, json.dumps(obj, **json_kwargs) + "\n")
