"""Keep numba's on-disk kernel cache consistent with the package sources.

numba drops a cached kernel when the kernel's own source file changes, but not
when a kernel it calls (and compiles into itself) changed in another file: after
an update of the sources, a cached kernel could go on running the old code of
its callees, silently. So the package records the size and modification time of
each of its source files next to the cache; when they differ from the recorded
ones, every cached kernel of the package is removed and compiles afresh on first
use (seconds, once).

`is_warm` / `mark_warm` record that an episode has run since the last such change,
so the kernels it uses are in the cache: parallel work compiles them once in the
parent first (`experiment.kernels.compile_kernels`) instead of in every worker at
once.
"""

from __future__ import annotations

import hashlib
from pathlib import Path

from navtuner_cli import atomic

ROOT = Path(__file__).resolve().parent
STAMP = "kernel-sources.stamp"
WARM = "kernels-warm.stamp"


def sources_digest(root: Path = ROOT) -> str:
    """Digest of the path, size and modification time of every source file under `root`."""
    h = hashlib.sha256()
    for p in sorted(root.rglob("*.py")):
        if "__pycache__" in p.parts:
            continue
        st = p.stat()
        h.update(f"{p.relative_to(root).as_posix()}:{st.st_size}:{st.st_mtime_ns}\n".encode())
    return h.hexdigest()


def check(root: Path = ROOT) -> bool:
    """Remove the cached kernels under `root` if its sources changed since they were
    cached; True if it removed them. A read-only install is left as it is."""
    digest = sources_digest(root)
    stamp = root / "__pycache__" / STAMP
    try:
        if stamp.read_text() == digest:
            return False
    except OSError:
        pass
    try:
        for f in root.rglob("*.nb[ic]"):
            if f.parent.name == "__pycache__":
                f.unlink(missing_ok=True)
        stamp.parent.mkdir(exist_ok=True)
        atomic.write_text(stamp, digest)
    except OSError:
        return False
    return True


def is_warm(root: Path | None = None) -> bool:
    """True if `mark_warm` ran since the sources last changed (root: the package)."""
    root = ROOT if root is None else root
    try:
        return (root / "__pycache__" / WARM).read_text() == sources_digest(root)
    except OSError:
        return False


def mark_warm(root: Path | None = None) -> None:
    """Record that the kernels of an episode are cached for the current sources."""
    root = ROOT if root is None else root
    stamp = root / "__pycache__" / WARM
    try:
        stamp.parent.mkdir(exist_ok=True)
        atomic.write_text(stamp, sources_digest(root))
    except OSError:
        pass
