"""Finding the files a tuner reads: trained models and best-value curves.

In this order: an explicit path in the tuner config (tuner.model,
tuner.best_values); else the newest matching file under the runs folder (by
modification time, ties broken by path so the choice is deterministic); else,
where `shipped` allows it (`paths.shipped`), the file shipped with the package
for the tuner's preset (`policy.shipped`, its sha256 checked). `resolve` fills
those paths in, so an experiment can record which files its episodes really
used; `locate` also says where each came from, as the line commands print.

Inside a study (`study` set, `paths.study`), a model found must have been trained
by that study: its checkpoint records the study's id when the study trains it.
"""

from __future__ import annotations

import dataclasses
import os
from pathlib import Path

from navtuner_cli.errors import NavTunerError
from navtuner_cli.policy import shipped as shipped_files
from navtuner_cli.runfolder import BEST_VALUES_FILE, MODEL_FILE, STATIC_BEST_FILE  # noqa: F401 - re-exported
from navtuner_cli.spec import TunerSpec
from navtuner_cli.vocab import MODEL_KINDS

# Where a file came from, as the provenance line says it.
FROM_CONFIG = {"model": "tuner.model", "best values": "tuner.best_values"}
FROM_RUNS = "runs folder"


@dataclasses.dataclass(frozen=True)
class Found:
    """A file a tuner reads: what it is, its path and where it came from."""

    what: str  # "model" | "best values" | "static best"
    path: Path
    source: str  # "tuner.model", "runs folder", "shipped, trained by ... at <commit>"

    def line(self, tuner: str) -> str:
        """`tuner dqn_7d: model runs/train_dqn_7d/models/dqn_7d/model.pt (runs folder)`"""
        return f"tuner {tuner}: {self.what} {shown(self.path)} ({self.source})"


def shown(path: Path) -> str:
    """`path` relative to the working directory when it lies below it."""
    path = Path(path)
    try:
        return str(path.resolve().relative_to(Path(os.getcwd()).resolve()))
    except ValueError:
        return str(path)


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


def _shipped(kind: str, preset: str, what: str) -> Found | None:
    entry = shipped_files.find(kind, preset)
    if entry is None:
        return None
    return Found(what, shipped_files.verified(entry), entry.provenance())


def find_model(spec: TunerSpec, runs_dir="runs", shipped: bool = True) -> Found:
    if spec.model:
        return Found("model", Path(spec.model).expanduser(), FROM_CONFIG["model"])
    rel = f"models/{spec.name}/{MODEL_FILE}"
    found = find_latest(runs_dir, rel)
    if found is not None:
        return Found("model", found, FROM_RUNS)
    got = _shipped(spec.kind, spec.name, "model") if shipped else None
    if got is None:
        also = "nor shipped; " if shipped else "(shipped models are off here); "
        raise NavTunerError(
            f"no trained model for tuner {spec.name!r}: none at {Path(runs_dir) / '**' / rel} "
            f"{also}train one or set tuner.model=PATH"
        )
    return got


def _find_table(
    spec: TunerSpec, runs_dir, filename: str, command: str, kind: str, what: str, shipped: bool
) -> Found:
    """`spec.best_values`, or the newest `filename` under `runs_dir` (written by
    `command`), or the shipped one."""
    if spec.best_values:
        return Found(what, Path(spec.best_values).expanduser(), FROM_CONFIG["best values"])
    found = find_latest(runs_dir, filename)
    if found is not None:
        return Found(what, found, FROM_RUNS)
    got = _shipped(kind, spec.name, what) if shipped else None
    if got is None:
        raise NavTunerError(
            f"no {filename} under {runs_dir}{'' if shipped else ' (shipped files are off here)'}:"
            f" run `{command}` first or set tuner.best_values=PATH"
        )
    return got


def find_best_values(spec: TunerSpec, runs_dir="runs", shipped: bool = True) -> Found:
    return _find_table(
        spec, runs_dir, BEST_VALUES_FILE, "navtuner collect", "oracle", "best values", shipped
    )


def find_static_best(spec: TunerSpec, runs_dir="runs", shipped: bool = True) -> Found:
    return _find_table(
        spec, runs_dir, STATIC_BEST_FILE, "navtuner tune-static", "static", "static best", shipped
    )


def model_path(spec: TunerSpec, runs_dir="runs", shipped: bool = True) -> Path:
    return find_model(spec, runs_dir, shipped).path


def best_values_path(spec: TunerSpec, runs_dir="runs", shipped: bool = True) -> Path:
    return find_best_values(spec, runs_dir, shipped).path


def static_best_path(spec: TunerSpec, runs_dir="runs", shipped: bool = True) -> Path:
    return find_static_best(spec, runs_dir, shipped).path


def check_study(path: Path, study: str) -> None:
    """Refuse a model not trained by the study `study` (its id, in the checkpoint's
    metadata when the study trains it)."""
    from navtuner_cli.policy import checkpoint

    _, meta = checkpoint.load(path)
    have = meta.get("study") or ""
    if have != study:
        by = f"another study (id {have})" if have else "no study"
        raise NavTunerError(
            f"model {path} was trained by {by}, not by this one (id {study}): a study "
            "evaluates only the models it trained; move the file out of the study folder"
        )


def locate(
    spec: TunerSpec, runs_dir="runs", shipped: bool = True, study: str = ""
) -> tuple[TunerSpec, Found | None]:
    """A copy of `spec` with the file it reads as an absolute path, and where that file
    came from (None for a tuner that reads no file)."""
    if spec.kind in MODEL_KINDS:
        found = find_model(spec, runs_dir, shipped)
        if study:
            check_study(found.path, study)
        return dataclasses.replace(spec, model=str(found.path.resolve())), found
    if spec.kind == "oracle":
        found = find_best_values(spec, runs_dir, shipped)
    elif spec.kind == "static":
        found = find_static_best(spec, runs_dir, shipped)
    else:
        return spec, None
    return dataclasses.replace(spec, best_values=str(found.path.resolve())), found


def resolve(spec: TunerSpec, runs_dir="runs", shipped: bool = True, study: str = "") -> TunerSpec:
    """A copy of `spec` with the files it reads as absolute paths."""
    return locate(spec, runs_dir, shipped, study)[0]
