"""Reading run directories: ledgers into one episode DataFrame, plus run metadata.

A run directory holds `ledger.sqlite`, or (Hydra multirun) several job folders
each holding one; both are found recursively. One DataFrame row is one episode,
with every sweep axis as a column and standard columns taken from the spec and
the result, so analysis never depends on how a sweep named its axes.
"""

from __future__ import annotations

import json
import math
import sqlite3
import warnings
from pathlib import Path

import pandas as pd

from navtuner_cli import params as P
from navtuner_cli.errors import NavTunerError, first_line
from navtuner_cli.experiment.ledger import LEDGER_NAME, Ledger, decode_record
from navtuner_cli.runfolder import EPISODES_TABLE
from navtuner_cli.worlds.difficulty import METRICS as DIFFICULTY_METRICS

RESULT_COLUMNS = (
    "outcome",
    "path_length",
    "time",
    "l_min",
    "spl",
    "replans",
    "wall_time",
    "obstacles_requested",
    "obstacles_placed",
    # BARN's per-run score and AT [s] (navtuner_cli.worlds.barn); NaN for other worlds
    # and for results recorded before them.
    "barn_score",
    "barn_time",
)
PARAM_COLUMNS = tuple(f"param.{n}" for n in P.NAMES)
# BARN world difficulty (navtuner_cli.worlds.difficulty); NaN for results recorded before it.
DIFFICULTY_COLUMNS = tuple(f"difficulty.{n}" for n in DIFFICULTY_METRICS)
STANDARD_COLUMNS = (
    "run",
    "key",
    "status",
    "world",
    "layout",
    "world_index",  # world.index: a BARN world's index (0 elsewhere; NaN before it existed)
    # world.start_jitter [m] / yaw_jitter [deg]: the start pose's seeded perturbation
    # (BARN's runs of one world; a noise floor elsewhere); NaN before they existed.
    "start_jitter",
    "yaw_jitter",
    "tuner",
    "tuner_kind",
    "tuner_model",
    # the robot's footprint radius [m] and the sensor's field of view [deg]: which robot
    # drove (the study's Turtlebot 2 and depth camera, or BARN's Jackal-like lidar robot)
    "robot_radius",
    "sensor_fov",
    "seed",
    "rho",
    "placement",
    "fraction",
    "max_obstacles",
    *PARAM_COLUMNS,
    "swept",
    *RESULT_COLUMNS,
    *DIFFICULTY_COLUMNS,
    # The library member a tuner held (its name; None for every other tuner): a
    # chooser's after its first decision (`ChooserTuner.record`), a DQN over library
    # members the one it held for most decisions (`DQNTuner.record`): result.extra.tuner.
    "member",
    # A DQN over library members: its decisions per member, "name:count;name:count"
    # in library order (`DQNTuner.record`; None for every other tuner).
    "member_decisions",
    "error",
    "finished_at",
    "host",
)
_NUMERIC = (
    "layout",
    "world_index",
    "start_jitter",
    "yaw_jitter",
    "robot_radius",
    "sensor_fov",
    "seed",
    "rho",
    "fraction",
    "max_obstacles",
    *PARAM_COLUMNS,
    "path_length",
    "time",
    "l_min",
    "spl",
    "replans",
    "wall_time",
    "obstacles_requested",
    "obstacles_placed",
    "barn_score",
    "barn_time",
    *DIFFICULTY_COLUMNS,
    "finished_at",
)


def find_ledgers(run_dir: Path | str) -> list[Path]:
    """Every ledger under `run_dir` (itself, or job folders at any depth), sorted; a
    folder with no ledger but an episodes table (an archived study's) counts its table."""
    run_dir = Path(run_dir)
    if run_dir.is_file():
        return [run_dir]
    if not run_dir.is_dir():
        raise NavTunerError(f"no such run directory: {run_dir}")
    found = list(run_dir.rglob(LEDGER_NAME))
    held = {p.parent for p in found}
    found += [p for p in run_dir.rglob(EPISODES_TABLE) if p.parent not in held]
    if not found:
        raise NavTunerError(f"no {LEDGER_NAME} (or {EPISODES_TABLE}) under {run_dir}")
    return sorted(found)


def write_table(folder: Path | str) -> Path:
    """The ledger of `folder` (that folder's only, not its job folders') as the flat
    episodes table `folder/episodes.csv.gz`: every standard column, no paths or traces."""
    folder = Path(folder)
    ledger = folder / LEDGER_NAME
    if not ledger.is_file():
        raise NavTunerError(f"no {LEDGER_NAME} in {folder}")
    rows = [episode_row(r, folder.name) for r in _read_ledger(ledger)]
    df = pd.DataFrame(rows).drop(columns="run")
    from navtuner_cli import atomic

    with atomic.atomic_path(folder / EPISODES_TABLE) as tmp:
        df.to_csv(tmp, index=False, compression="gzip")
    return folder / EPISODES_TABLE


def _read_table(path: Path, run: str) -> list[dict]:
    try:
        df = pd.read_csv(path, compression="gzip", low_memory=False)
    except Exception as exc:  # a damaged or truncated table
        raise NavTunerError(f"unreadable episodes table {path}: {first_line(exc)}") from None
    if "key" not in df or "status" not in df:
        raise NavTunerError(f"{path} is not an episodes table (no key or status column)")
    df = df.astype(object).where(df.notna(), None)
    return [{**r, "run": run} for r in df.to_dict("records")]


def _run_name(ledger: Path, root: Path) -> str:
    """The run's name: the root's name, plus the job folder for nested ledgers."""
    root = root if root.is_dir() else root.parent
    rel = ledger.parent.relative_to(root)
    return root.resolve().name if str(rel) == "." else f"{root.resolve().name}/{rel.as_posix()}"


def _fraction(obstacles: dict, world: dict) -> float:
    count = obstacles.get("count")
    if count is not None:
        top = world.get("max_obstacles") or 0
        return round(float(count) / top, 6) if top else math.nan
    return round(float(obstacles.get("fraction", 0.0)), 6)


def _swept(axes: dict) -> str | None:
    """Tunable parameters this episode's sweep varies, named by the last key part."""
    names = sorted({k.rsplit(".", 1)[-1] for k in axes} & set(P.NAMES))
    return ",".join(names) if names else None


def episode_row(record: dict, run: str) -> dict:
    """One ledger record as a flat row (see STANDARD_COLUMNS)."""
    spec = record.get("spec") or {}
    world = spec.get("world") or {}
    obstacles = spec.get("obstacles") or {}
    tuner = spec.get("tuner") or {}
    planner = spec.get("planner") or {}
    overrides = tuner.get("params") or {}
    axes = record.get("axes") or {}
    row: dict = {str(k): v for k, v in axes.items()}
    row.update(
        run=run,
        key=record["key"],
        status=record["status"],
        world=world.get("name"),
        layout=world.get("layout"),
        world_index=world.get("index"),
        start_jitter=world.get("start_jitter"),
        yaw_jitter=world.get("yaw_jitter"),
        tuner=tuner.get("name"),
        tuner_kind=tuner.get("kind"),
        tuner_model=tuner.get("model") or None,
        robot_radius=(spec.get("robot") or {}).get("radius"),
        sensor_fov=(spec.get("sensor") or {}).get("fov_deg"),
        seed=spec.get("seed"),
        rho=obstacles.get("rho"),
        placement=obstacles.get("placement"),
        fraction=_fraction(obstacles, world),
        max_obstacles=world.get("max_obstacles"),
        swept=_swept(axes),
        error=record.get("error"),
        finished_at=record.get("finished_at"),
        host=record.get("host"),
    )
    for name in P.NAMES:
        value = overrides.get(name, planner.get(name, getattr(P.DEFAULTS, name)))
        row[f"param.{name}"] = value
    result = record.get("result") or {}
    for col in RESULT_COLUMNS:
        row[col] = result.get(col)
    difficulty = result.get("difficulty") or {}
    for name, col in zip(DIFFICULTY_METRICS, DIFFICULTY_COLUMNS, strict=True):
        row[col] = difficulty.get(name)
    said = (result.get("extra") or {}).get("tuner") or {}
    row["member"] = _member(said)
    counts = said.get("members")
    row["member_decisions"] = ";".join(f"{k}:{int(v)}" for k, v in counts.items()) if counts else None
    if record["status"] == "error" and not row["outcome"]:
        row["outcome"] = "error"
    return row


# The driven path and parameter trace are most of a result's bytes and no table
# or figure uses them; dropping them inside SQLite reads a ledger about 10x
# faster than `Ledger.records()` (5000 episodes with 1500-sample paths: 1.1 s
# vs 11 s). Any SQLite without the JSON functions falls back to records().
_FAST_QUERY = (
    "SELECT key, status, axes, spec, json_remove(result, '$.path', '$.param_trace', '$.extra.samples'),"
    " error, finished_at, host FROM episodes ORDER BY finished_at, key"
)


def _member(said: dict):
    """The library member of an episode's tuner record (see the `member` column)."""
    if said.get("member") is not None:
        return said["member"]
    counts = said.get("members") or {}
    if not counts or max(counts.values()) <= 0:
        return None
    return max(counts, key=lambda name: counts[name])  # the first of a tie: library order


def _fast_records(path: Path) -> list[dict]:
    db = sqlite3.connect(str(path), timeout=60.0)
    try:
        rows = db.execute(_FAST_QUERY).fetchall()
    finally:
        db.close()
    return [decode_record(row) for row in rows]


def _read_ledger(path: Path) -> list[dict]:
    try:
        with Ledger(path, create=False) as ledger:  # validates the file and its schema
            try:
                return _fast_records(ledger.path)
            except sqlite3.OperationalError:
                return list(ledger.records())
    except NavTunerError:
        raise
    except (ValueError, KeyError, TypeError) as exc:  # a record's JSON is damaged
        raise NavTunerError(f"unreadable ledger {path}: {type(exc).__name__}: {exc}") from None
    except sqlite3.DatabaseError as exc:  # raised while iterating rows
        raise NavTunerError(f"unreadable ledger {path}: {exc}") from None


def load(run_dirs) -> pd.DataFrame:
    """One row per episode of every ledger under `run_dirs` (a path or a list of paths).

    A key present in several ledgers is kept once (a finished record over an
    error one, else the first seen) and a warning says how many were dropped;
    `df.attrs["notes"]` keeps those messages for the report.
    """
    if isinstance(run_dirs, str | Path):
        run_dirs = [run_dirs]
    run_dirs = [Path(p) for p in run_dirs]
    if not run_dirs:
        raise NavTunerError("no run directory given")
    rows: list[dict] = []
    notes: list[str] = []
    for root in run_dirs:
        for path in find_ledgers(root):
            run = _run_name(path, root)
            if path.name == EPISODES_TABLE:
                rows.extend(_read_table(path, run))
                continue
            records = _read_ledger(path)
            if not records:
                raise NavTunerError(f"empty ledger {path}: no episodes recorded")
            try:
                rows.extend(episode_row(r, run) for r in records)
            except (KeyError, TypeError, AttributeError) as exc:
                raise NavTunerError(f"unreadable ledger {path}: bad record ({exc})") from None
    df = pd.DataFrame(rows)
    for col in STANDARD_COLUMNS:
        if col not in df:
            df[col] = None
    for col in _NUMERIC:
        df[col] = pd.to_numeric(df[col], errors="coerce")
    # Prefer a finished record when the same episode was retried in another run.
    order = df["status"].map({"done": 0, "error": 1}).fillna(2)
    df = df.assign(_order=order).sort_values("_order", kind="stable")
    dup = df.duplicated("key", keep="first")
    if dup.any():
        msg = f"{int(dup.sum())} duplicate episode(s) found in several ledgers; kept one of each"
        warnings.warn(msg, stacklevel=2)
        notes.append(msg)
    df = df[~dup].drop(columns="_order").sort_index().reset_index(drop=True)
    front = [c for c in STANDARD_COLUMNS if c in df]
    df = df[front + [c for c in df.columns if c not in front]]
    df.attrs["notes"] = notes
    return df


def run_metadata(run_dirs) -> list[dict]:
    """Per ledger folder: run name, config.yaml text, meta.json content, episode counts."""
    if isinstance(run_dirs, str | Path):
        run_dirs = [run_dirs]
    out = []
    for root in map(Path, run_dirs):
        for path in find_ledgers(root):
            folder = path.parent
            entry: dict = {"run": _run_name(path, root), "path": str(folder)}
            entry["config"] = _first_text(folder, root, "config.yaml")
            meta_text = _first_text(folder, root, "meta.json")
            try:
                entry["meta"] = json.loads(meta_text) if meta_text else {}
            except json.JSONDecodeError:
                entry["meta"] = {"error": "meta.json is not valid JSON"}
            out.append(entry)
    return out


def _first_text(folder: Path, root: Path, name: str) -> str | None:
    """`name` in the ledger's folder, else in the folders above it up to the run root."""
    root = (root if root.is_dir() else root.parent).resolve()
    here = folder.resolve()
    while True:
        candidate = here / name
        if candidate.is_file():
            return candidate.read_text(errors="replace")
        if here == root or here.parent == here:
            return None
        here = here.parent


def find_files(run_dirs, name: str) -> list[Path]:
    """Files called `name` anywhere under the run directories, sorted per directory."""
    if isinstance(run_dirs, str | Path):
        run_dirs = [run_dirs]
    found: list[Path] = []
    for root in map(Path, run_dirs):
        if root.is_file():
            root = root.parent
        found.extend(
            p for p in sorted(root.rglob(name)) if "report" not in p.relative_to(root).parts
        )
    return found


def read_train_log(path: Path | str) -> pd.DataFrame:
    """A DQN train_log.csv as numbers (an empty loss before learning starts reads NaN)."""
    path = Path(path)
    try:
        log = pd.read_csv(path)
    except Exception as exc:
        raise NavTunerError(f"unreadable training log {path}: {exc}") from None
    missing = {"rollout", "return", "sr_window", "epsilon", "loss"} - set(log.columns)
    if missing:
        raise NavTunerError(f"training log {path} lacks columns {sorted(missing)}")
    for col in log.columns:
        if col != "outcome":
            log[col] = pd.to_numeric(log[col], errors="coerce")
    return log


def read_eval_log(path: Path | str, reference: bool = False) -> pd.DataFrame:
    """A greedy evaluation's eval_log.csv (or eval_reference.csv) as numbers."""
    from navtuner_cli.runfolder import EVAL_COLUMNS
    from navtuner_cli.runfolder import EVAL_REFERENCE_COLUMNS as REFERENCE_COLUMNS

    path = Path(path)
    try:
        log = pd.read_csv(path)
    except Exception as exc:
        raise NavTunerError(
            f"unreadable greedy evaluation file {path}: {str(exc).strip()[:200]}"
        ) from None
    need = set(REFERENCE_COLUMNS if reference else EVAL_COLUMNS)
    missing = need - set(log.columns)
    if missing or log.empty:
        raise NavTunerError(f"{path} is not a greedy evaluation file (missing {sorted(missing)})")
    for col in log.columns:
        if col != "config":
            log[col] = pd.to_numeric(log[col], errors="coerce")
    return log
