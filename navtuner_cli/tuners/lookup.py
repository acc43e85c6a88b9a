"""Finding the files a tuner reads: trained models and best-value curves.

An explicit path in the tuner config wins; an empty one means "the newest
matching file under the runs folder" (by modification time, ties broken by
path so the choice is deterministic). `resolve` fills those paths in, so an
experiment can record which files its episodes really used.
"""

from __future__ import annotations

import dataclasses
from pathlib import Path

from navtuner_cli.errors import NavTunerError
from navtuner_cli.runfolder import BEST_VALUES_FILE, MODEL_FILE, STATIC_BEST_FILE  # noqa: F401 - re-exported
from navtuner_cli.spec import TunerSpec
from navtuner_cli.vocab import LEARNED_KINDS as MODEL_KINDS


def find_latest(runs_dir, filename: str) -> Path | None:
    """Newest `runs_dir/**/filename` (`filename` may hold folders, e.g.
    models/NAME/model.pt), or None when there is none."""
    root = Path(runs_dir).expanduser()
    if not root.is_dir():
        return None
    hits = [p for p in root.glob(f"**/{filename}") if p.is_file()]
    if not hits:
        return None
    return max(hits, key=lambda p: (p.stat().st_mtime_ns, str(p)))


def model_path(spec: TunerSpec, runs_dir="runs") -> Path:
    if spec.model:
        return Path(spec.model).expanduser()
    rel = f"models/{spec.name}/{MODEL_FILE}"
    found = find_latest(runs_dir, rel)
    if found is None:
        raise NavTunerError(
            f"no trained model for tuner {spec.name!r}: none at {Path(runs_dir) / '**' / rel}; "
            "train one or set tuner.model=PATH"
        )
    return found


def _table_path(spec: TunerSpec, runs_dir, filename: str, command: str) -> Path:
    """`spec.best_values`, or the newest `filename` under `runs_dir` (written by `command`)."""
    if spec.best_values:
        return Path(spec.best_values).expanduser()
    found = find_latest(runs_dir, filename)
    if found is None:
        raise NavTunerError(
            f"no {filename} under {runs_dir}: run `{command}` first "
            "or set tuner.best_values=PATH"
        )
    return found


def best_values_path(spec: TunerSpec, runs_dir="runs") -> Path:
    return _table_path(spec, runs_dir, BEST_VALUES_FILE, "navtuner collect")


def static_best_path(spec: TunerSpec, runs_dir="runs") -> Path:
    return _table_path(spec, runs_dir, STATIC_BEST_FILE, "navtuner tune-static")


def resolve(spec: TunerSpec, runs_dir="runs") -> TunerSpec:
    """A copy of `spec` with the files it reads as absolute paths."""
    if spec.kind in MODEL_KINDS:
        return dataclasses.replace(spec, model=str(model_path(spec, runs_dir).resolve()))
    if spec.kind == "oracle":
        return dataclasses.replace(
            spec, best_values=str(best_values_path(spec, runs_dir).resolve())
        )
    if spec.kind == "static":
        return dataclasses.replace(
            spec, best_values=str(static_best_path(spec, runs_dir).resolve())
        )
    return spec
