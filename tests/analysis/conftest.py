"""Synthetic run directories with hand-chosen outcomes, written through the real Ledger.

Every number the analysis tests expect is derivable by hand from the tables in
this file:

EVAL (worlds maze and sector, max 200 obstacles, levels 0 / 0.5 / 1.0, seeds 0-3):
  successful seeds per (world, tuner, level), everything else a collision:
    maze   fixed           0: 0123   0.5: 012    1.0: 0
    maze   dqn_2d_scratch  0: 0123   0.5: 0123   1.0: 01
    maze   dqn_7d          0: 0123   0.5: 0123   1.0: 013
    sector fixed           0: 012    0.5: 01     1.0: 01
    sector dqn_2d_scratch  0: 0123   0.5: 012    1.0: 12
    sector dqn_7d          0: 0123   0.5: 0123   1.0: 012
  path length = 10 + 10 * level + seed + {fixed: 0, dqn_2d_scratch: 1, dqn_7d: 2} [m],
  time = 2 * path length [s]; obstacles placed = 200 * level - 2 * seed (level > 0).
  Difficulty (every set): closest obstacle 1 - level / 2, visibility 3 - level,
  dispersion 4 + 4 * level + seed / 10, characteristic dimension 2.5 - level,
  tortuosity 1.1 + seed / 100.
  Plus one error episode: maze, dqn_7d, level 0.5, seed 4.

LAYOUT (maze layout 1, level 1.0, seeds 0-3): fixed succeeds on 01, dqn_7d on 0123.

SWEEP (maze, uniform, level 0.5, seeds 0-3; S = success with that path length,
C = collision, T = timeout; time = 3 * path length unless given):
  max_depth          rho 0.75: 1.5: S30 S32 S34 C | 3.0: S56 S60 C T | 4.5: S50 C C C
                     rho 1.5:  1.5: S20 S22 C C   | 3.0: S24 S24 S26 S26 | 4.5: S23 x4
  planner_frequency  rho 0.75: 0.25: S40 S42 C C  | 1.0: S45 C C C
                     rho 1.5:  0.25: S25 x4 (time 100) | 1.0: S25 x4 (time 90)
"""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from navtuner_cli.experiment.ledger import Ledger
from navtuner_cli.experiment.result import EpisodeResult
from navtuner_cli.spec import EpisodeSpec, ObstacleSpec, TunerSpec, WorldSpec

TUNER_KIND = {"fixed": "fixed", "oracle": "oracle"}
OFFSET = {"fixed": 0.0, "dqn_2d_scratch": 1.0, "dqn_7d": 2.0}

EVAL_SUCCESS = {
    ("maze", "fixed"): {0.0: "0123", 0.5: "012", 1.0: "0"},
    ("maze", "dqn_2d_scratch"): {0.0: "0123", 0.5: "0123", 1.0: "01"},
    ("maze", "dqn_7d"): {0.0: "0123", 0.5: "0123", 1.0: "013"},
    ("sector", "fixed"): {0.0: "012", 0.5: "01", 1.0: "01"},
    ("sector", "dqn_2d_scratch"): {0.0: "0123", 0.5: "012", 1.0: "12"},
    ("sector", "dqn_7d"): {0.0: "0123", 0.5: "0123", 1.0: "012"},
}

SWEEP = {
    ("max_depth", 0.75): {
        1.5: ["S30", "S32", "S34", "C"],
        3.0: ["S56", "S60", "C", "T"],
        4.5: ["S50", "C", "C", "C"],
    },
    ("max_depth", 1.5): {
        1.5: ["S20", "S22", "C", "C"],
        3.0: ["S24", "S24", "S26", "S26"],
        4.5: ["S23"] * 4,
    },
    ("planner_frequency", 0.75): {0.25: ["S40", "S42", "C", "C"], 1.0: ["S45", "C", "C", "C"]},
    ("planner_frequency", 1.5): {0.25: ["S25/100"] * 4, 1.0: ["S25/90"] * 4},
}


def make_episode(
    *,
    world: str = "maze",
    layout: int = 0,
    fraction: float = 0.0,
    tuner: str = "fixed",
    seed: int = 0,
    outcome: str = "success",
    path_length: float = 10.0,
    time: float | None = None,
    placed: int | None = None,
    rho: float = 1.0,
    placement: str = "uniform",
    params: dict | None = None,
    max_obstacles: int = 200,
    kind: str | None = None,
):
    """(spec, result) of one synthetic episode; the tuner kind is `kind`, else fixed or
    oracle for those two names and dqn for any other."""
    spec = EpisodeSpec(
        world=WorldSpec(name=world, layout=layout, max_obstacles=max_obstacles),
        obstacles=ObstacleSpec(fraction=fraction, rho=rho, placement=placement),
        tuner=TunerSpec(
            name=tuner, kind=kind or TUNER_KIND.get(tuner, "dqn"), params=dict(params or {})
        ),
        seed=seed,
    )
    requested = round(fraction * max_obstacles)
    l_min = 10.0
    result = EpisodeResult(
        outcome=outcome,
        path_length=float(path_length),
        time=float(2 * path_length if time is None else time),
        l_min=l_min,
        spl=l_min / max(path_length, l_min) if outcome == "success" else 0.0,
        replans=3,
        wall_time=0.5,
        world=world,
        seed=seed,
        tuner=tuner,
        start=[0.0, 0.0, 0.0],
        goal=[5.0, 5.0],
        obstacles_requested=requested,
        obstacles_placed=requested if placed is None else placed,
        difficulty={
            "distance_closest_obstacle": 1.0 - 0.5 * fraction,
            "average_visibility": 3.0 - fraction,
            "dispersion": 4.0 + 4.0 * fraction + 0.1 * seed,
            "characteristic_dimension": 2.5 - fraction,
            "tortuosity": 1.1 + 0.01 * seed,
        },
    )
    return spec, result


def write_run(run_dir: Path, episodes, errors=(), config: bool = True, meta: bool = True) -> Path:
    """A run directory: ledger with `episodes` [(axes, spec, result)] and `errors`
    [(axes, spec, traceback)], plus config.yaml and meta.json."""
    run_dir = Path(run_dir)
    run_dir.mkdir(parents=True, exist_ok=True)
    with Ledger(run_dir) as ledger:
        for axes, spec, result in episodes:
            ledger.record(spec.key(), axes, spec.to_dict(), result=result.to_dict())
        for axes, spec, tb in errors:
            ledger.record(spec.key(), axes, spec.to_dict(), error=tb)
    if config:
        (run_dir / "config.yaml").write_text(f"name: {run_dir.name}\nseeds: 4\n")
    if meta:
        (run_dir / "meta.json").write_text(
            json.dumps({"code_version": "v0.1.0-test", "created": "2024-01-01T00:00:00"})
        )
    return run_dir


def eval_episodes():
    out = []
    for (world, tuner), levels in EVAL_SUCCESS.items():
        for level, ok in levels.items():
            for seed in range(4):
                pl = 10 + 10 * level + seed + OFFSET[tuner]
                spec, result = make_episode(
                    world=world,
                    fraction=level,
                    tuner=tuner,
                    seed=seed,
                    outcome="success" if str(seed) in ok else "collision",
                    path_length=pl,
                    placed=round(200 * level) - 2 * seed if level > 0 else 0,
                    placement="nonuniform",
                )
                axes = {"world": world, "obstacles.fraction": level, "tuner": tuner}
                out.append((axes, spec, result))
    return out


def eval_errors():
    spec, _ = make_episode(
        world="maze", fraction=0.5, tuner="dqn_7d", seed=4, placement="nonuniform"
    )
    axes = {"world": "maze", "obstacles.fraction": 0.5, "tuner": "dqn_7d"}
    return [(axes, spec, "Traceback (most recent call last):\nRuntimeError: planner diverged")]


def layout_episodes():
    out = []
    for tuner, ok in (("fixed", "01"), ("dqn_7d", "0123")):
        for seed in range(4):
            spec, result = make_episode(
                world="maze",
                layout=1,
                fraction=1.0,
                tuner=tuner,
                seed=seed,
                outcome="success" if str(seed) in ok else "collision",
                path_length=30 + seed,
                placed=200,
                placement="nonuniform",
            )
            axes = {"world": "maze", "world.layout": 1, "tuner": tuner}
            out.append((axes, spec, result))
    return out


def sweep_episodes():
    out = []
    for (param, rho), values in SWEEP.items():
        for value, runs in values.items():
            for seed, code in enumerate(runs):
                if code.startswith("S"):
                    pl, _, t = code[1:].partition("/")
                    pl = float(pl)
                    time = float(t) if t else 3 * pl
                    outcome = "success"
                else:
                    pl, time = 15.0, 600.0
                    outcome = {"C": "collision", "T": "timeout"}[code]
                spec, result = make_episode(
                    fraction=0.5,
                    rho=rho,
                    seed=seed,
                    outcome=outcome,
                    path_length=pl,
                    time=time,
                    params={param: value},
                )
                axes = {"obstacles.rho": rho, f"tuner.params.{param}": value}
                out.append((axes, spec, result))
    return out


def train_log(path: Path, rollouts: int = 40) -> Path:
    path.parent.mkdir(parents=True, exist_ok=True)
    lines = ["rollout,steps,return,outcome,success,sr_window,epsilon,loss,lr"]
    for i in range(1, rollouts + 1):
        ok = i % 3 != 0
        loss = "" if i < 5 else f"{10.0 / i:.4f}"
        lines.append(
            f"{i},{50 + i},{(800 if ok else -1000) - 5 * i},{'success' if ok else 'collision'},"
            f"{int(ok)},{min(1.0, i / rollouts):.3f},{max(0.05, 1 - i / rollouts):.3f},{loss},0.001"
        )
    path.write_text("\n".join(lines) + "\n")
    return path


def greedy_logs(folder: Path) -> Path:
    """eval_log.csv (SR 20 % -> 60 % over 3 snapshots of 10 episodes) and
    eval_reference.csv (DV 40 %, best fixed d_LA 1.5 m, f_GP 0.5 Hz 50 %)."""
    folder.mkdir(parents=True, exist_ok=True)
    (folder / "eval_log.csv").write_text(
        "rollout,episodes,successes,sr,sr_lo,sr_hi,spl\n"
        "0,10,2,0.2,0.057,0.51,0.15\n100,10,4,0.4,0.168,0.687,0.3\n200,10,6,0.6,0.313,0.832,0.45\n"
    )
    (folder / "eval_reference.csv").write_text(
        "config,max_depth,planner_frequency,episodes,successes,sr,sr_lo,sr_hi,dv,best\n"
        "\"d_LA 1.5 m, f_GP 0.5 Hz\",1.5,0.5,10,5,0.5,0.237,0.763,0,1\n"
        "\"d_LA 3 m, f_GP 1 Hz\",3.0,1.0,10,4,0.4,0.168,0.687,1,0\n"
    )
    return folder


@pytest.fixture
def eval_run(tmp_path) -> Path:
    return write_run(tmp_path / "eval", eval_episodes(), eval_errors())


@pytest.fixture
def layout_run(tmp_path) -> Path:
    return write_run(tmp_path / "layout", layout_episodes())


@pytest.fixture
def sweep_run(tmp_path) -> Path:
    return write_run(tmp_path / "sweep", sweep_episodes())
