"""Fixed test worlds (campus, sector, office) loaded from their data files.

A data file (YAML, under conf/world/data/) lists everything about the world:

    name: sector
    bounds: [xmin, ymin, xmax, ymax]
    walls: [[xmin, ymin, xmax, ymax], ...]      # the known map
    zones: [[xmin, ymin, xmax, ymax], ...]      # where random obstacles may stand
    region_area: [xmin, ymin, xmax, ymax]       # split into regions x regions for density
    starts: [[x, y, yaw], ...]
    goals: [[x, y, yaw], ...]                   # only for goal_rule: goals
    goal_rule: goals | other | nearest          # how the goal follows from the start
    goal_nearest: 3                             # nearest: choose among the k nearest poses
    goal_min_distance: 0.0                      # goals closer to the start are skipped [m]

Worlds differ only by their data; no code branches on a world's name.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache
from pathlib import Path

import numpy as np

from navtuner_cli.errors import NavTunerError

GOAL_RULES = ("goals", "other", "nearest")


@dataclass(frozen=True, eq=False)  # identity hash: instances are cached per file
class FixedWorldData:
    name: str
    bounds: tuple[float, float, float, float]
    walls: np.ndarray  # (N, 4)
    zones: np.ndarray  # (Z, 4)
    region_area: tuple[float, float, float, float]
    starts: np.ndarray  # (S, 3)
    goals: np.ndarray  # (G, 3); equal to starts unless goal_rule is "goals"
    goal_rule: str
    goal_nearest: int
    goal_min_distance: float


def data_path(data: str) -> Path:
    from navtuner_cli.paths import conf_dir

    p = Path(data).expanduser()
    if not p.is_absolute():
        p = conf_dir() / "world" / "data" / p
    return p


def _rects(raw, what: str, path: Path) -> np.ndarray:
    try:
        a = np.asarray(raw if raw is not None else [], dtype=float).reshape(-1, 4)
    except (TypeError, ValueError):
        raise NavTunerError(f"{path}: {what} must be a list of [xmin, ymin, xmax, ymax]") from None
    if len(a) and np.any(a[:, 2] <= a[:, 0]) | np.any(a[:, 3] <= a[:, 1]):
        raise NavTunerError(f"{path}: every rectangle in {what} needs xmax > xmin and ymax > ymin")
    return a


def _poses(raw, what: str, path: Path) -> np.ndarray:
    try:
        a = np.asarray(raw if raw is not None else [], dtype=float).reshape(-1, 3)
    except (TypeError, ValueError):
        raise NavTunerError(f"{path}: {what} must be a list of [x, y, yaw]") from None
    return a


@lru_cache(maxsize=16)
def _load(path_str: str, mtime: float) -> FixedWorldData:
    import yaml

    path = Path(path_str)
    try:
        raw = yaml.safe_load(path.read_text())
    except yaml.YAMLError as exc:
        raise NavTunerError(f"{path}: not valid YAML ({str(exc).splitlines()[0]})") from None
    if not isinstance(raw, dict):
        raise NavTunerError(f"{path}: expected a mapping of world data")
    try:
        bounds = tuple(float(v) for v in raw["bounds"])
    except (KeyError, TypeError, ValueError):
        raise NavTunerError(f"{path}: bounds must be [xmin, ymin, xmax, ymax]") from None
    if len(bounds) != 4 or bounds[2] <= bounds[0] or bounds[3] <= bounds[1]:
        raise NavTunerError(f"{path}: bounds must be [xmin, ymin, xmax, ymax]")
    walls = _rects(raw.get("walls"), "walls", path)
    zones = _rects(raw.get("zones"), "zones", path)
    area_raw = raw.get("region_area")
    if area_raw is None:
        area = (
            (
                float(zones[:, 0].min()),
                float(zones[:, 1].min()),
                float(zones[:, 2].max()),
                float(zones[:, 3].max()),
            )
            if len(zones)
            else bounds
        )
    else:
        area = tuple(float(v) for v in _rects(area_raw, "region_area", path)[0])
    starts = _poses(raw.get("starts"), "starts", path)
    rule = str(raw.get("goal_rule", "other"))
    if rule not in GOAL_RULES:
        raise NavTunerError(f"{path}: goal_rule must be one of {', '.join(GOAL_RULES)}")
    goals = _poses(raw.get("goals"), "goals", path) if rule == "goals" else starts
    if len(starts) < 1 or len(goals) < 1 or (rule != "goals" and len(starts) < 2):
        raise NavTunerError(f"{path}: needs start poses and goal poses")
    data = FixedWorldData(
        name=str(raw.get("name", path.stem)),
        bounds=bounds,  # type: ignore[arg-type]
        walls=walls,
        zones=zones,
        region_area=area,  # type: ignore[arg-type]
        starts=starts,
        goals=goals,
        goal_rule=rule,
        goal_nearest=int(raw.get("goal_nearest", 3)),
        goal_min_distance=float(raw.get("goal_min_distance", 0.0)),
    )
    for i in range(len(starts)):
        if len(goal_choices(data, i)) == 0:
            raise NavTunerError(f"{path}: start pose {i} has no goal under goal_rule {rule}")
    return data


def load_world_data(data: str) -> FixedWorldData:
    path = data_path(data)
    if not path.is_file():
        raise NavTunerError(f"world data file not found: {path}")
    return _load(str(path), path.stat().st_mtime)


def goal_choices(data: FixedWorldData, start_index: int) -> np.ndarray:
    """Indices into `data.goals` the goal may take for a given start."""
    start = data.starts[start_index, :2]
    d = np.hypot(data.goals[:, 0] - start[0], data.goals[:, 1] - start[1])
    others = np.flatnonzero(d > max(1e-6, data.goal_min_distance))
    if data.goal_rule == "nearest":
        order = others[np.argsort(d[others], kind="stable")]
        return order[: max(1, data.goal_nearest)]
    return others
