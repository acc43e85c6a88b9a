"""BARN, the Benchmark for Autonomous Robot Navigation: its 300 static worlds, their
start and goal, reference paths, the test protocol's worlds and the per-run score.

The worlds are those of the BARN Challenge repository (github.com/Daffan/the-barn-challenge,
commit bf5a226f, MIT licence, Copyright (c) 2022 Zifan Xu), introduced by Perille,
Truong, Xiao and Stone, "Benchmarking Metric Ground Navigation" (SSRR 2020).
`navtuner_cli.worlds.barn_data` turns the published archive into the compact file
this module reads (conf/world/data/barn/, with the licence and a README).

Every world is a field of cylinders (r = 0.075 m) on a 0.15 m lattice: a start box
below y = 5 m and the obstacle field, y 5-9.5 m, 30 columns wide (x -4.5 to 0 m).
The robot starts at (-2.25, 3.0) m heading +y and must come within 1 m of
(-2.25, 13.0) m in 100 s, the clock starting once it has moved 0.1 m.
"""

from __future__ import annotations

import gzip
import json
import math
from dataclasses import dataclass
from functools import lru_cache

import numpy as np

from navtuner_cli.errors import NavTunerError

WORLDS = 300
CELL = 0.15  # lattice spacing of the cylinders and of the generator's grid [m]
CYLINDER_RADIUS = 0.075  # [m]
START = (-2.25, 3.0, 1.57)  # x, y [m], yaw [rad]
GOAL = (-2.25, 13.0)  # x, y [m]
GOAL_RADIUS = 1.0  # success: the robot centre within this of the goal [m]
TIME_LIMIT = 100.0  # [s], counted from the clock start
CLOCK_START_DISTANCE = 0.1  # the clock starts once the robot is this far from its start [m]
REFERENCE_SPEED = 2.0  # the metric's optimal time is the path length at this speed [m/s]
# The start box: between the centres of its outer columns and back row, up to the
# field's first row (y = 5 m); a jittered start stays inside it.
START_BOX = (-4.425, 0.075, -0.075, 5.0)  # xmin, ymin, xmax, ymax [m]
# What the simulation covers: the start box and field (x -4.5 to 0 m, y 0 to 9.6 m)
# with 1.5 m around them and 2 m beyond the goal.
BOUNDS = (-6.0, -1.0, 1.5, 15.0)

# The test protocol: 50 worlds, every sixth, 10 runs each; the other 250 are the
# worlds a learner may train on (APPLR trained over 250 of them).
TEST_WORLDS: tuple[int, ...] = tuple(range(0, WORLDS, 6))
TRAIN_WORLDS: tuple[int, ...] = tuple(i for i in range(WORLDS) if i % 6)
TEST_RUNS = 10
# Episode seeds of BARN runs, disjoint from every other stage (collection 0-49, static
# searches 20000-29999, greedy curves 90000+, powered evaluation 100000-100499,
# evaluation 300000+, DQN training >= 2^30): test runs from TEST_SEED_START (the 10
# runs of the protocol: 400000-400009), runs on the training worlds from
# TRAIN_SEED_START.
TEST_SEED_START = 400000
TRAIN_SEED_START = 410000

DATA_FILE = "barn/barn_worlds.json.gz"  # under conf/world/data/


def cells_to_xy(cells) -> np.ndarray:
    """(K, 2) generator grid cells (column, row) -> (K, 2) metres, as the challenge's
    run.py maps them: (x * 0.15 - 0.075 - 4.5, y * 0.15 + 0.075 + 5.0)."""
    c = np.asarray(cells, dtype=float).reshape(-1, 2)
    return np.stack(
        [c[:, 0] * CELL - CYLINDER_RADIUS - 30 * CELL, c[:, 1] * CELL + CYLINDER_RADIUS + 5.0],
        axis=1,
    )


def reference_path(cells) -> np.ndarray:
    """The metric's reference polyline [m]: start -> the mapped cells -> goal."""
    return np.vstack([np.asarray(START[:2]), cells_to_xy(cells), np.asarray(GOAL)])


def path_length(path) -> float:
    """Length of a polyline [m]."""
    p = np.asarray(path, dtype=float).reshape(-1, 2)
    return float(np.hypot(*np.diff(p, axis=0).T).sum()) if len(p) > 1 else 0.0


def optimal_time(length: float) -> float:
    """OT: the reference path at REFERENCE_SPEED [s]."""
    return float(length) / REFERENCE_SPEED


def score(success: bool, length: float, actual_time: float) -> float:
    """BARN's per-run score, success * OT / clip(AT, 2 OT, 8 OT): at most 0.5 (AT up to
    twice the optimal time), 0.125 for a success 8x slower than optimal or more, 0 for a
    failure. `length`: the reference path [m]; `actual_time`: AT [s]."""
    if not success:
        return 0.0
    ot = optimal_time(length)
    if not (ot > 0.0 and math.isfinite(actual_time)):
        raise ValueError(
            f"score needs a positive optimal time and a finite time, got {ot}, {actual_time}"
        )
    return ot / min(max(float(actual_time), 2.0 * ot), 8.0 * ot)


def score_bound(length: float, max_v: float, start_jitter: float = 0.0) -> float:
    """The best score a robot whose top speed is `max_v` [m/s] can reach on a world whose
    reference path is `length` [m]: from where the clock starts (CLOCK_START_DISTANCE
    from a start up to `start_jitter` [m] off per axis) to the goal circle is at least
    the straight line, so AT >= that distance / max_v. A robot slower than
    REFERENCE_SPEED / 2 never reaches the 0.5 cap (AT <= 2 OT)."""
    dx, dy = GOAL[0] - START[0], GOAL[1] - START[1]
    reach = math.hypot(dx, dy) - math.hypot(start_jitter, start_jitter)
    reach -= GOAL_RADIUS + CLOCK_START_DISTANCE
    return score(True, length, reach / float(max_v))


@dataclass(frozen=True, eq=False)
class BarnWorld:
    index: int
    cylinders: np.ndarray  # (N, 2) centres [m]
    radius: float  # [m]
    path: np.ndarray  # (K, 2) reference polyline [m], start and goal included

    @property
    def path_length(self) -> float:
        return path_length(self.path)


@lru_cache(maxsize=2)
def _load(path_str: str, mtime: float) -> tuple[BarnWorld, ...]:
    try:
        with gzip.open(path_str, "rt", encoding="utf-8") as f:
            raw = json.load(f)
        worlds = tuple(
            BarnWorld(
                index=int(w["index"]),
                cylinders=np.asarray(w["cylinders"], dtype=float).reshape(-1, 2),
                radius=float(w["radius"]),
                path=np.asarray(w["path"], dtype=float).reshape(-1, 2),
            )
            for w in raw["worlds"]
        )
    except (OSError, EOFError, ValueError, KeyError, TypeError) as exc:
        raise NavTunerError(
            f"unreadable BARN data {path_str}: {type(exc).__name__}: {exc}"
        ) from None
    if [w.index for w in worlds] != list(range(len(worlds))):
        raise NavTunerError(f"BARN data {path_str}: worlds are not indexed 0..{len(worlds) - 1}")
    for w in worlds:
        for a in (w.cylinders, w.path):
            a.setflags(write=False)
    return worlds


def load_worlds(data: str = DATA_FILE) -> tuple[BarnWorld, ...]:
    """Every world of the BARN data file `data` (under conf/world/data/ unless absolute)."""
    from navtuner_cli.worlds.scene_data import data_path

    path = data_path(data)
    if not path.is_file():
        raise NavTunerError(
            f"BARN data file not found: {path} (`python -m navtuner_cli.worlds.barn_data` writes it)"
        )
    return _load(str(path), path.stat().st_mtime)


def load_world(data: str, index: int) -> BarnWorld:
    """World `index` of the BARN data file; a NavTunerError for an index it lacks."""
    worlds = load_worlds(data)
    if not 0 <= int(index) < len(worlds):
        raise NavTunerError(
            f"world.index must be in 0..{len(worlds) - 1} (BARN has {len(worlds)} worlds), got {index}"
        )
    return worlds[int(index)]
