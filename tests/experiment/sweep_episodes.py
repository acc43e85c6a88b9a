"""Deterministic stand-in episode functions for sweep tests (importable by workers).

Each derives its outcome from the spec alone (a Generator seeded from the spec
hash), so any process gives the same result; variants sleep or raise.
"""

from __future__ import annotations

import os
import time
from pathlib import Path

import numpy as np

from navtuner_cli.experiment.result import EpisodeResult
from navtuner_cli.spec import EpisodeSpec


def quick(spec: EpisodeSpec) -> EpisodeResult:
    t0 = time.perf_counter()
    rng = np.random.default_rng(int(spec.key()[:12], 16))
    # Denser worlds fail more often, so a grid's success rate depends on its axes.
    p_success = 1.0 - 0.5 * float(spec.obstacles.fraction)
    outcome = "success" if rng.random() < p_success else "collision"
    length = float(10.0 + 5.0 * rng.random())
    return EpisodeResult(
        outcome=outcome,
        path_length=length,
        time=length / 0.5,
        l_min=10.0,
        spl=10.0 / length if outcome == "success" else 0.0,
        replans=int(rng.integers(1, 20)),
        wall_time=time.perf_counter() - t0,
        world=spec.world.name,
        seed=spec.seed,
        tuner=spec.tuner.name,
        start=[0.0, 0.0, 0.0],
        goal=[5.0, 5.0],
        obstacles_requested=0,
        obstacles_placed=0,
    )


def slow(spec: EpisodeSpec) -> EpisodeResult:
    time.sleep(0.2)
    return quick(spec)


GATE = "NAVTUNER_TEST_GATE"  # a folder (see `make_gate`): episodes past its first ones wait


def make_gate(folder: Path, free: int) -> dict:
    """A gate in `folder` that lets the first `free` episodes through and holds every
    later one until `open_gate`; the environment a command's workers need to see it."""
    folder.mkdir(parents=True, exist_ok=True)
    (folder / "free").write_text(str(free))
    return {GATE: str(folder)}


def open_gate(folder: Path) -> None:
    (folder / "open").touch()


def held_at_gate(folder: Path) -> bool:
    """True once an episode past the free ones has started (and waits)."""
    return (folder / f"started-{int((folder / 'free').read_text())}").exists()


def wait_at_gate() -> None:
    """Where the environment names a gate: take the next start number (creating
    `started-<n>` exclusively, so each number has one owner across processes); from
    number `free` on, wait until the gate opens. A test then acts on these files
    instead of racing a clock against the workers. The wait gives up after 10
    minutes, so a failed test leaves no worker behind for long."""
    folder = os.environ.get(GATE)
    if not folder:
        return
    gate = Path(folder)
    n = 0
    while True:
        try:
            (gate / f"started-{n}").open("x").close()
            break
        except FileExistsError:
            n += 1
    if n < int((gate / "free").read_text()):
        return
    give_up = time.monotonic() + 600
    while not (gate / "open").exists() and time.monotonic() < give_up:
        time.sleep(0.01)


def gated(spec: EpisodeSpec) -> EpisodeResult:
    """`quick`, held at the environment's gate (`wait_at_gate`) when there is one."""
    wait_at_gate()
    return quick(spec)


def failing(spec: EpisodeSpec) -> EpisodeResult:
    """Raises for seeds 3, 7, 11, ... ; otherwise like `quick`."""
    if spec.seed % 4 == 3:
        raise RuntimeError(f"synthetic failure at seed {spec.seed}")
    return quick(spec)


def as_dict(spec: EpisodeSpec) -> dict:
    return quick(spec).to_dict()


def wrong_type(spec: EpisodeSpec) -> int:
    return 42


def healing(spec: EpisodeSpec) -> EpisodeResult:
    """Like `failing` until SWEEP_TEST_HEALED=1 is set (a fixed bug, same config)."""
    import os

    if spec.seed % 4 == 3 and os.environ.get("SWEEP_TEST_HEALED") != "1":
        raise RuntimeError(f"synthetic failure at seed {spec.seed}")
    return quick(spec)


def thread_env(spec: EpisodeSpec) -> EpisodeResult:
    """Reports the worker's thread-pool settings in `extra`."""
    import os

    result = quick(spec)
    result.extra = {v: os.environ.get(v) for v in ("OMP_NUM_THREADS", "NUMBA_NUM_THREADS")}
    return result



def kills_worker(spec: EpisodeSpec) -> EpisodeResult:
    """Kills its own worker process at seed 3, every time; otherwise like `slow`."""
    import os
    import signal

    if spec.seed == 3:
        os.kill(os.getpid(), signal.SIGKILL)
    return slow(spec)
