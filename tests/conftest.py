"""Suite-wide set-up: the numba kernels are compiled once, before any test runs.

On a fresh checkout nothing is in numba's cache. Left to the tests, every pytest
worker (the suite runs on several, `-n` in pyproject) would compile the same
kernels at once inside whichever test first runs an episode, and that test's
time would hold a minute of compiling. Compiled here, in the controller before
the workers start (on every core, callees first: `experiment.kernels`), each kernel
compiles once and the workers load it from the cache. `NAVTUNER_TEST_PRECOMPILE=0`
skips it (a test that wants a cold cache makes its own package tree, see
tests/test_kernel_cache.py).
"""

from __future__ import annotations

import os
import sys
import time
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).resolve().parent / "nav"))


def pytest_sessionstart(session):
    if hasattr(session.config, "workerinput") or os.environ.get("NAVTUNER_TEST_PRECOMPILE") == "0":
        return  # an xdist worker: the controller compiled them before starting it
    from planner_warmup import warmup

    from navtuner_cli.config import load_spec
    from navtuner_cli.experiment.kernels import compile_kernels

    t0 = time.perf_counter()
    compiled = compile_kernels(load_spec([]), workers=os.cpu_count() or 1)  # on every core
    warmup()  # the planners' kernels that an episode may not reach (a fresh plan, a blocked one)
    if compiled:
        print(f"compiled the numba kernels in {time.perf_counter() - t0:.0f} s", file=sys.stderr)


@pytest.fixture
def nothing_shipped(tmp_path, monkeypatch):
    """The package's shipped tuner files (navtuner_cli/shipped/) out of the way: a
    preset then finds only what its config or the runs folder names."""
    from navtuner_cli.policy import shipped

    folder = tmp_path / "nothing_shipped"
    folder.mkdir()
    (folder / "manifest.json").write_text('{"version": 1, "files": []}')
    monkeypatch.setattr(shipped, "ROOT", folder)
    return folder
