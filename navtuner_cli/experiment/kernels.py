"""Compile the package's numba kernels on several cores at once, callees first.

On a fresh install every kernel compiles on first use, one after the other: about a
minute on one core before the first episode moves. `kernels.json` (next to this
file) lists each kernel the first episode of a run uses (module, name, argument
types), the kernels it calls and the seconds its own compile took. `compile_all`
hands them to worker processes in dependency order (a kernel only once every kernel
it calls is in numba's on-disk cache, so each compiles once, in one worker) and
longest remaining chain first; the episode that follows then loads them from the
cache. The argument types are pickled numba types: a list written by another numba
version, a kernel that has gone or changed its types, or a worker that fails costs
only time, because whatever is not in the cache compiles on first use as before.

After a change of a kernel's argument types or of what it calls, write the list
again (tests/test_kernel_list.py fails while it is out of date):

    python -m navtuner_cli.experiment.kernels record
"""

from __future__ import annotations

import base64
import importlib
import json
import os
import pickle
import sys
import time
from collections.abc import Callable, Iterable
from dataclasses import dataclass, field
from pathlib import Path

from navtuner_cli.spec import EpisodeSpec

LIST_FILE = Path(__file__).resolve().parent / "kernels.json"
PACKAGE = "navtuner_cli."
# Sim time of the episode that compiles the kernels before parallel work [s]: past the
# first tuner call and a few global replans.
COMPILE_EPISODE_TIME = 6.0
# Compile processes at most: the longest chain of callers in the recorded times is a
# quarter of their sum, so more than 4 would only wait (and each costs an interpreter).
MAX_WORKERS = 4


@dataclass
class Kernel:
    """One compiled kernel: `module:qualname` with its argument types."""

    module: str
    qualname: str
    args: str  # base64 of the pickled tuple of numba argument types
    seconds: float = 0.0  # its own compile time when recorded (callees excluded)
    calls: list[int] = field(default_factory=list)  # indices of the kernels it calls


def encode_args(args) -> str:
    return base64.b64encode(pickle.dumps(tuple(args), protocol=4)).decode("ascii")


def decode_args(text: str) -> tuple:
    return pickle.loads(base64.b64decode(text))  # noqa: S301 - the package's own file


def read_list(path: Path = LIST_FILE) -> list[Kernel] | None:
    """The recorded kernels, or None if there is no list or it was written by another
    numba version (its pickled types would not load the same)."""
    import numba

    try:
        data = json.loads(path.read_text())
    except (OSError, ValueError):
        return None
    if data.get("numba") != numba.__version__:
        return None
    return [Kernel(**k) for k in data.get("kernels", [])]


def dispatcher(kernel: Kernel):
    obj = importlib.import_module(kernel.module)
    for part in kernel.qualname.split("."):
        obj = getattr(obj, part)
    return obj


def compile_one(module: str, qualname: str, args: str) -> None:
    """In a worker: compile one kernel into the cache (or load it from there)."""
    dispatcher(Kernel(module, qualname, args)).compile(decode_args(args))


def _callers(kernels: list[Kernel]) -> list[list[int]]:
    """Per kernel, the indices of the kernels that call it."""
    callers: list[list[int]] = [[] for _ in kernels]
    for i, k in enumerate(kernels):
        for c in k.calls:
            callers[c].append(i)
    return callers


def priorities(kernels: list[Kernel]) -> list[float]:
    """Each kernel's longest chain of compile seconds from it up to a kernel nothing
    calls (itself included): the order in which ready kernels are handed out."""
    callers = _callers(kernels)
    memo: dict[int, float] = {}

    def level(i: int) -> float:
        if i not in memo:
            memo[i] = kernels[i].seconds + max((level(j) for j in callers[i]), default=0.0)
        return memo[i]

    return [level(i) for i in range(len(kernels))]


def schedule(kernels: list[Kernel], submit: Callable, wait: Callable, slots: int) -> list[int]:
    """Run every kernel through `submit(i)` (returns a future) once all the kernels it
    calls have finished, at most `slots` at a time, highest priority first; `wait(futures)`
    returns the finished ones. Returns the order in which kernels were submitted. A
    failed kernel counts as finished: its callers then compile it themselves."""
    prio = priorities(kernels)
    waiting = {i: set(k.calls) for i, k in enumerate(kernels)}
    callers = _callers(kernels)
    ready = [i for i, deps in waiting.items() if not deps]
    running: dict = {}
    order: list[int] = []
    while ready or running:
        ready.sort(key=lambda i: (prio[i], -i))
        while ready and len(running) < slots:
            i = ready.pop()
            order.append(i)
            running[submit(i)] = i
        for fut in wait(list(running)):
            i = running.pop(fut)
            for j in callers[i]:
                waiting[j].discard(i)
                if not waiting[j]:
                    ready.append(j)
    return order


def compile_all(workers: int, kernels: list[Kernel] | None = None) -> bool:
    """Compile the listed kernels in `workers` processes (at most MAX_WORKERS) into
    numba's cache; False if there is nothing to do it with (no list, one worker) or
    the pool failed to start."""
    from concurrent.futures import FIRST_COMPLETED
    from concurrent.futures import wait as wait_futures

    kernels = read_list() if kernels is None else kernels
    workers = min(workers, MAX_WORKERS)
    if not kernels or workers < 2:
        return False
    # A pool of its own, shut down after: joblib's sweeps keep loky's shared one.
    from joblib.externals.loky import ProcessPoolExecutor

    from navtuner_cli.experiment.executors import THREAD_VARS

    try:
        pool = ProcessPoolExecutor(max_workers=workers, env=dict.fromkeys(THREAD_VARS, "1"))
    except Exception:  # noqa: BLE001 - no pool: the kernels compile on first use
        return False

    def submit(i):
        k = kernels[i]
        return pool.submit(compile_one, k.module, k.qualname, k.args)

    def wait(futures):
        return wait_futures(futures, return_when=FIRST_COMPLETED).done

    try:
        schedule(kernels, submit, wait, workers)
    finally:
        pool.shutdown(wait=True)
    return True


# ---------------------------------------------------------------------- compiling


def compile_kernels(spec: EpisodeSpec, workers: int = 1) -> bool:
    """Compile the numba kernels an episode like `spec` uses, here, unless an episode
    has done so since the package's sources last changed; True if it compiled.

    Worker processes load compiled kernels from numba's cache, but a kernel not yet
    in the cache is compiled by every worker that needs it, all at once: on a fresh
    install the first parallel sweep spent about a minute per worker on it. So the
    listed kernels compile first in `workers` processes, callees first and each once,
    and then a short episode here compiles whatever else it needs and checks that the
    rest load. It drives with the fixed tuner (tuners have
    no kernels, and a learned one would load its model here). A failing episode is
    left for the work itself to report."""
    from navtuner_cli import _kernel_cache

    if _kernel_cache.is_warm():
        return False
    if workers > 1:
        compile_all(workers)
    try:
        _compile_episode(spec)
    except Exception:  # noqa: BLE001 - the same episode fails again in the work, recorded there
        return False
    _kernel_cache.mark_warm()
    return True


def _compile_episode(spec: EpisodeSpec) -> None:
    from dataclasses import replace

    from navtuner_cli.experiment import episode as episode_module
    from navtuner_cli.spec import TunerSpec

    timeout = min(float(spec.episode.timeout), COMPILE_EPISODE_TIME)
    episode = replace(spec.episode, timeout=timeout, record_trace=False)
    episode_module.simulate(replace(spec, tuner=TunerSpec(), episode=episode))


def compile_episode() -> None:
    """The short episode whose kernels the list holds: the default
    configuration's world (the training maze) with its obstacles."""
    from navtuner_cli.config import load_spec

    _compile_episode(load_spec(["obstacles.fraction=1.0"]))


# ---------------------------------------------------------------------- recording


def record_from_events(buffer: Iterable) -> list[Kernel]:
    """The package's kernels from a numba compile-event recording (nested start / end
    events): each with the kernels compiled while it compiled (its callees) and its own
    seconds. Kernels of numba itself (overload implementations) are folded into the
    package kernel that compiled them."""
    index: dict[tuple, int] = {}
    kernels: list[Kernel] = []
    stack: list[list] = []  # [node index or None, start, seconds of nested package kernels]
    for ts, ev in buffer:
        d = ev.data["dispatcher"]
        module = d.py_func.__module__
        node = None
        if module.startswith(PACKAGE) and "<locals>" not in d.py_func.__qualname__:
            key = (module, d.py_func.__qualname__, str(ev.data["args"]))
            if key not in index:
                index[key] = len(kernels)
                kernels.append(Kernel(module, d.py_func.__qualname__, encode_args(ev.data["args"])))
            node = index[key]
        if ev.is_start:
            if node is not None:
                parent = next((f[0] for f in reversed(stack) if f[0] is not None), None)
                if parent is not None and node not in kernels[parent].calls:
                    kernels[parent].calls.append(node)
            stack.append([node, ts, 0.0])
        else:
            node, start, nested = stack.pop()
            if node is None:
                continue
            took = ts - start
            kernels[node].seconds += took - nested
            outer = next((f for f in reversed(stack) if f[0] is not None), None)
            if outer is not None:
                outer[2] += took
    return kernels


def write_list(kernels: list[Kernel], path: Path = LIST_FILE) -> Path:
    import numba

    from navtuner_cli import atomic

    data = {
        "numba": numba.__version__,
        "written_by": "python -m navtuner_cli.experiment.kernels record",
        "kernels": [
            {
                "module": k.module,
                "qualname": k.qualname,
                "args": k.args,
                "seconds": round(k.seconds, 3),
                "calls": sorted(k.calls),
            }
            for k in kernels
        ],
    }
    return atomic.write_text(path, json.dumps(data, indent=1) + "\n")


def _record() -> None:
    """Compile the kernels of the compile episode in a fresh cache (a subprocess with
    its own NUMBA_CACHE_DIR) and write the list."""
    import subprocess
    import tempfile

    with tempfile.TemporaryDirectory() as cache:
        env = {**os.environ, "NUMBA_CACHE_DIR": cache}
        subprocess.run(
            [sys.executable, "-m", "navtuner_cli.experiment.kernels", "_record_here"],
            env=env,
            check=True,
        )


def _record_here() -> None:
    from numba.core import event

    rec = event.RecordingListener()
    event.register("numba:compile", rec)
    t0 = time.perf_counter()
    compile_episode()
    kernels = record_from_events(rec.buffer)
    path = write_list(kernels)
    total = sum(k.seconds for k in kernels)
    print(f"{len(kernels)} kernels, {total:.1f} s of compile ({time.perf_counter() - t0:.1f} s "
          f"wall) -> {path}")  # fmt: skip


if __name__ == "__main__":
    {"record": _record, "_record_here": _record_here}[sys.argv[1]]()
