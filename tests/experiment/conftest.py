"""Shared fixtures of the sweep tests: a private runs directory and worker import paths."""

from __future__ import annotations

import sys
from pathlib import Path

import pytest

HERE = Path(__file__).resolve().parent

# Worker processes (loky, dask, CLI subprocesses) import the stand-in episodes from here.
if str(HERE) not in sys.path:
    sys.path.insert(0, str(HERE))


@pytest.fixture
def runs(tmp_path) -> Path:
    return tmp_path / "runs"


@pytest.fixture
def base(runs) -> list[str]:
    """Overrides of a small sweep on the quick stand-in episode."""
    return [
        f"paths.runs_dir={runs}",
        "sweep.episode_fn=sweep_episodes:quick",
        "executor.n_jobs=1",
    ]
