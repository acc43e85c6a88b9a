"""A study's archive: the small outputs of its finished units, kept where a later
checkout finds them (`navtuner reproduce --archive DIR`, e.g. a folder under
version control).

After each unit the study copies into DIR, at the same paths as in the study folder:

    reproduce.json                          every unit done so far, with its wall time
    conf/tuner/<name>.yaml                  the fixed presets the baselines stage wrote
    <collection>/best_values.json (+ .png)  the oracle's values
    <collection>/models/<preset>/model.pt   supervised weights (+ train_log.csv)
    train_<preset>/models/<preset>/...      DQN weights only (no target network, optimiser
                                            or replay buffer), train_log.csv, eval_log.csv,
                                            eval_reference.csv and their figures
    <static name>/static_best.json, static_trials.csv, static_search.png
    */episodes.csv.gz                       every ledger of the unit as flat rows
                                            (analysis.loading.write_table; no paths or
                                            traces), beside its config.yaml and meta.json
    report/                                 the report

Never the collection's samples, replay buffers, training states, snapshots or the
ledgers themselves. A study folder with no reproduce.json started with --archive
DIR is first filled from DIR (`restore`), so a fresh checkout goes on from the last
archived unit: the evaluation needs only the weights and values files, the report
only the episode tables. A unit that was running when the archive was last written
runs again from its start.
"""

from __future__ import annotations

import shutil
from collections.abc import Iterable
from pathlib import Path

from navtuner_cli import atomic
from navtuner_cli.errors import NavTunerError
from navtuner_cli.pipelines.study.units import Study, Unit
from navtuner_cli.runfolder import (
    BEST_VALUES_FILE,
    BEST_VALUES_STEM,
    CONFIG_NAME,
    EVAL_LOG,
    EVAL_REFERENCE_FILE,
    GREEDY_CURVE_FILE,
    LEDGER_NAME,
    META_NAME,
    MODEL_FILE,
    MODELS_DIR,
    STATIC_BEST_FILE,
    STATIC_SEARCH_STEM,
    STUDY_STATE_FILE,
    TRAIN_CURVES_FILE,
    TRAIN_LOG_FILE,
    TRIALS_FILE,
)

REPORT_DIR = "report"


def _ledger_folders(root: Path) -> list[Path]:
    return sorted(p.parent for p in root.rglob(LEDGER_NAME)) if root.is_dir() else []


def unit_files(study: Study, unit: Unit) -> tuple[list[str], list[str], list[Path]]:
    """What `unit` keeps: (files copied as they are, models copied as weights only,
    ledger folders kept as episode tables), paths relative to the study folder."""
    out = study.out
    plain: list[str] = []
    models: list[str] = []
    tables: list[Path] = []
    if unit.stage == "collect":
        name = unit.info["name"]
        plain += [f"{name}/{BEST_VALUES_FILE}", f"{name}/{BEST_VALUES_STEM}.png"]
        tables += _ledger_folders(out / name)
    elif unit.stage == "supervised":
        base = f"{unit.info['collect']}/{MODELS_DIR}/{unit.info['preset']}"
        models.append(f"{base}/{MODEL_FILE}")
        plain.append(f"{base}/{TRAIN_LOG_FILE}")
    elif unit.stage == "dqn":
        preset = unit.info["preset"]
        base = f"train_{preset}/{MODELS_DIR}/{preset}"
        models.append(f"{base}/{MODEL_FILE}")
        plain += [f"{base}/{f}" for f in (TRAIN_LOG_FILE, EVAL_LOG, EVAL_REFERENCE_FILE,
                                           GREEDY_CURVE_FILE, TRAIN_CURVES_FILE)]  # fmt: skip
        tables += _ledger_folders(out / f"train_{preset}")
    elif unit.stage == "baselines":
        name = unit.info.get("name") or unit.info["mode"]
        plain.append(f"conf/tuner/{name}.yaml")
        if unit.info["kind"] == "static":
            plain += [f"{name}/{f}" for f in (STATIC_BEST_FILE, TRIALS_FILE,
                                               f"{STATIC_SEARCH_STEM}.png")]  # fmt: skip
            tables += _ledger_folders(out / name)
    elif unit.stage == "evaluate":
        tables += _ledger_folders(out / f"eval_{unit.info['scene']}")
    return plain, models, tables


def save(study: Study, unit: Unit, dest: Path) -> list[Path]:
    """Copy `unit`'s small outputs and the study's reproduce.json into `dest`."""
    from analysis.loading import write_table
    from navtuner_cli.policy.shipped import weights_only

    out = study.out
    plain, models, tables = unit_files(study, unit)
    written = []
    for rel in plain:
        if (out / rel).is_file():
            written.append(_copy(out / rel, dest / rel))
    for rel in models:
        if not (out / rel).is_file():
            raise NavTunerError(f"{unit.name} finished without {out / rel}")
        target = dest / rel
        target.parent.mkdir(parents=True, exist_ok=True)
        kind = _model_kind(out / rel)
        with atomic.atomic_path(target) as tmp:
            weights_only(out / rel, tmp, kind)
        written.append(target)
    for folder in tables:
        table = write_table(folder)
        written.append(_copy(table, dest / table.relative_to(out)))
        for name in (CONFIG_NAME, META_NAME):  # what the ledger's episodes ran
            if (folder / name).is_file():
                written.append(_copy(folder / name, dest / (folder / name).relative_to(out)))
    if unit.stage == "report" and (out / REPORT_DIR).is_dir():
        shutil.rmtree(dest / REPORT_DIR, ignore_errors=True)
        shutil.copytree(out / REPORT_DIR, dest / REPORT_DIR)
        written.append(dest / REPORT_DIR)
    written.append(_copy(out / STUDY_STATE_FILE, dest / STUDY_STATE_FILE))
    return written


def _model_kind(path: Path) -> str:
    from navtuner_cli.policy import checkpoint

    return str(checkpoint.load(path)[1].get("kind"))


def _copy(src: Path, dest: Path) -> Path:
    dest.parent.mkdir(parents=True, exist_ok=True)
    with atomic.atomic_path(dest) as tmp:
        shutil.copyfile(src, tmp)
    return dest


def restore(out: Path, archive: Path) -> int:
    """Fill the study folder `out` (no reproduce.json yet) from `archive`; returns the
    number of files copied. The report is drawn again, not copied."""
    if not (archive / STUDY_STATE_FILE).is_file():
        return 0
    n = 0
    for src in _files(archive):
        rel = src.relative_to(archive)
        if rel.parts[0] == REPORT_DIR:
            continue
        dest = out / rel
        if not dest.exists():
            _copy(src, dest)
            n += 1
    return n


def _files(root: Path) -> Iterable[Path]:
    return sorted(p for p in root.rglob("*") if p.is_file())
