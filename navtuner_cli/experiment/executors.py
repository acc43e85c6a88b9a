"""Executors: run episode functions on specs, locally (joblib/loky) or on a dask cluster.

A worker receives the episode function as a dotted "module:function" string and
the spec as a plain dict, so any process can rebuild the episode from data
alone. `run_one` never raises for an episode's own failure: it returns the
traceback, and the parent records it. Results stream back in completion order;
the parent alone writes the ledger.

A worker process that dies (killed, out of memory, a crash in C code) takes its
episode with it, and joblib cannot say which of the episodes in flight it was. The
local executor then runs each of those again alone in a fresh worker: one whose
worker dies again is returned as an error (`worker_lost`), the others as usual, and
the rest of the sweep goes on in parallel. On dask, the scheduler retries a lost
task itself and an episode it gives up on is returned as an error the same way.
"""

from __future__ import annotations

import importlib
import os
import sys
import time
import traceback
import uuid
import warnings
from collections.abc import Callable, Iterable, Iterator

from navtuner_cli.errors import NavTunerError
from navtuner_cli.experiment.result import EpisodeResult
from navtuner_cli.spec import EpisodeSpec

# One thread per worker: n_jobs processes x library thread pools would oversubscribe the cores.
THREAD_VARS = (
    "OMP_NUM_THREADS",
    "OPENBLAS_NUM_THREADS",
    "MKL_NUM_THREADS",
    "BLIS_NUM_THREADS",
    "VECLIB_MAXIMUM_THREADS",
    "NUMEXPR_NUM_THREADS",
    "NUMBA_NUM_THREADS",
)

_fn_cache: dict[str, Callable] = {}
_threads_limited = False


def resolve_fn(path: str) -> Callable:
    """Import "module:function" (or "module.function")."""
    if path in _fn_cache:
        return _fn_cache[path]
    module_name, sep, attr = path.partition(":")
    if not sep:
        module_name, _, attr = path.rpartition(".")
    if not module_name or not attr:
        raise NavTunerError(f"sweep.episode_fn {path!r} is not of the form module:function")
    try:
        module = importlib.import_module(module_name)
    except ImportError as exc:
        raise NavTunerError(
            f"sweep.episode_fn {path!r}: cannot import {module_name}: {exc}"
        ) from None
    fn = getattr(module, attr, None)
    if not callable(fn):
        raise NavTunerError(f"sweep.episode_fn {path!r}: {module_name} has no function {attr!r}")
    _fn_cache[path] = fn
    return fn


def limit_threads() -> None:
    """Pin library thread pools of this worker process to one thread (idempotent)."""
    global _threads_limited
    if _threads_limited:
        return
    for var in THREAD_VARS:
        os.environ[var] = "1"
    import sys

    if "torch" in sys.modules:
        sys.modules["torch"].set_num_threads(1)
    _threads_limited = True


def ignore_interrupts() -> None:
    """Worker-process initializer: Ctrl-C reaches every process of the terminal's
    process group, but only the parent acts on it (it records what finished, stops
    the workers and says how to resume); a worker would only print a traceback."""
    import signal

    signal.signal(signal.SIGINT, signal.SIG_IGN)


def run_one(fn_path: str, key: str, spec: dict, in_worker: bool = True) -> dict:
    """Run one episode; return {key, status, result, error, wall_time}, never raising."""
    if in_worker:
        limit_threads()
    t0 = time.perf_counter()
    try:
        fn = resolve_fn(fn_path)
        out = fn(EpisodeSpec.from_dict(spec))
        if isinstance(out, EpisodeResult):
            out = out.to_dict()
        elif not isinstance(out, dict):
            raise TypeError(f"{fn_path} returned {type(out).__name__}, not EpisodeResult or dict")
        return {
            "key": key,
            "status": "done",
            "result": out,
            "error": None,
            "wall_time": time.perf_counter() - t0,
        }
    except Exception:
        return {
            "key": key,
            "status": "error",
            "result": None,
            "error": traceback.format_exc(),
            "wall_time": time.perf_counter() - t0,
        }


def worker_lost(key: str, reason: str) -> dict:
    """The record of an episode whose worker process died under it."""
    return {
        "key": key,
        "status": "error",
        "result": None,
        "error": f"WorkerLost: the worker process running this episode died ({reason})\n",
        "wall_time": 0.0,
    }


# On Ctrl-C joblib warns that the tasks in flight were cancelled; the interrupt already
# says, in one line, that finished episodes are kept and how to go on.
warnings.filterwarnings(
    "ignore", message=r".*tasks which were still being processed by the workers have been cancelled",
    category=UserWarning,
)


class LocalExecutor:
    """joblib on this machine: loky worker processes, or in-process when n_jobs is 1."""

    def __init__(self, n_jobs: int = 0, backend: str = "loky"):
        if not isinstance(n_jobs, int) or n_jobs < 0:
            raise NavTunerError(f"executor.n_jobs must be >= 0 (0 = all cores), got {n_jobs!r}")
        if backend not in ("loky", "multiprocessing"):
            raise NavTunerError(
                f"executor.backend must be loky or multiprocessing, got {backend!r}"
            )
        self.n_jobs = n_jobs or (os.cpu_count() or 1)
        self.backend = backend

    def describe(self) -> str:
        return f"local ({self.n_jobs} {'process' if self.n_jobs == 1 else 'processes'})"

    def map(self, fn_path: str, items: Iterable[tuple[str, dict]]) -> Iterator[dict]:
        items = list(items)
        if self.n_jobs == 1:
            # In-process: no pool start-up, and a debugger or profiler sees the episode.
            # (Not for a lone episode of a parallel sweep: one that kills its process
            # would take the sweep with it.)
            for key, spec in items:
                yield run_one(fn_path, key, spec, in_worker=False)
            return
        from concurrent.futures.process import BrokenProcessPool as StdBroken

        from joblib.externals.loky.process_executor import BrokenProcessPool

        run_batch = self._joblib if self.backend == "loky" else self._stdlib
        pending = dict(items)  # not yet returned, in order
        suspects: list[str] = []  # in flight when a worker died: each runs again alone
        while pending:
            solo = suspects.pop(0) if suspects else None
            batch = [(solo, pending[solo])] if solo is not None else list(pending.items())
            handed: list[str] = []  # the keys the pool has taken, as it takes them
            try:
                for out in run_batch(fn_path, batch, handed):
                    pending.pop(out["key"], None)
                    yield out
            except (BrokenProcessPool, StdBroken) as exc:
                if solo is not None:
                    reason = str(exc).strip().splitlines()[0] if str(exc).strip() else ""
                    del pending[solo]
                    yield worker_lost(solo, reason[:300] or "worker lost")
                else:
                    suspects = [k for k in handed if k in pending]

    def _joblib(self, fn_path: str, batch, handed: list[str]) -> Iterator[dict]:
        from joblib import Parallel, delayed, parallel_config

        calls = _calls(delayed(run_one), fn_path, batch, handed)
        with parallel_config(
            backend="loky", inner_max_num_threads=1, initializer=ignore_interrupts
        ):
            parallel = Parallel(
                n_jobs=max(2, min(self.n_jobs, len(batch))),  # 1 would run in-process
                return_as="generator_unordered",
                batch_size=1,  # each record reaches the ledger as soon as its episode ends
                pre_dispatch="2*n_jobs",
            )
            yield from parallel(calls)

    def _stdlib(self, fn_path: str, batch, handed: list[str]) -> Iterator[dict]:
        """The standard library's process pool (backend multiprocessing): unlike joblib's
        multiprocessing backend, it notices a dead worker (BrokenProcessPool) instead of
        waiting for its result forever."""
        import multiprocessing
        from concurrent.futures import FIRST_COMPLETED, ProcessPoolExecutor, wait

        n = min(self.n_jobs, len(batch))
        pool = ProcessPoolExecutor(
            max_workers=n,
            mp_context=multiprocessing.get_context("spawn"),
            initializer=_stdlib_worker,
        )
        todo = iter(batch)
        flying: dict = {}
        try:
            while True:
                while len(flying) < 2 * n:  # as joblib's pre_dispatch="2*n_jobs"
                    nxt = next(todo, None)
                    if nxt is None:
                        break
                    flying[pool.submit(run_one, fn_path, *nxt)] = nxt[0]
                    handed.append(nxt[0])
                if not flying:
                    return
                done, _ = wait(flying, return_when=FIRST_COMPLETED)
                for fut in done:
                    del flying[fut]
                    yield fut.result()  # BrokenProcessPool when a worker died
        finally:
            for proc in list(getattr(pool, "_processes", {}).values()):
                if proc.is_alive() and (flying or sys.exc_info()[0] is not None):
                    proc.terminate()  # interrupted or broken: do not wait for running episodes
            pool.shutdown(wait=True, cancel_futures=True)

    def close(self) -> None:
        pass


def _stdlib_worker() -> None:
    ignore_interrupts()
    limit_threads()


def _calls(call, fn_path: str, items: list[tuple[str, dict]], handed: list[str]) -> Iterator:
    """The calls of `items`, noting in `handed` each key as joblib takes it."""
    for key, spec in items:
        handed.append(key)
        yield call(fn_path, key, spec)


class DaskExecutor:
    """An existing dask.distributed cluster, reached at `address`."""

    def __init__(self, address: str, connect_timeout: float = 10.0):
        if not address:
            raise NavTunerError("executor=dask needs executor.address=tcp://HOST:PORT")
        import logging

        try:
            from distributed import Client
        except ImportError:
            raise NavTunerError(
                'executor=dask needs dask.distributed: pip install "navtuner[cluster]"'
            ) from None

        # A failed connection logs its own traceback-laden warnings; the one-line error suffices.
        quiet = [logging.getLogger(n) for n in ("distributed", "distributed.comm.core")]
        levels = [lg.level for lg in quiet]
        for lg in quiet:
            lg.setLevel(logging.CRITICAL)
        try:
            self.client = Client(address, timeout=connect_timeout)
        except Exception as exc:
            reason = str(exc).strip().splitlines()[0] if str(exc).strip() else type(exc).__name__
            raise NavTunerError(f"cannot reach the dask scheduler at {address}: {reason}") from None
        finally:
            for lg, level in zip(quiet, levels, strict=True):
                lg.setLevel(level)
        self.address = address

    def describe(self) -> str:
        workers = self.client.scheduler_info().get("workers", {})
        threads = sum(w.get("nthreads", 0) for w in workers.values())
        return f"dask at {self.address} ({len(workers)} workers, {threads} threads)"

    def map(self, fn_path: str, items: Iterable[tuple[str, dict]]) -> Iterator[dict]:
        from distributed import as_completed

        items = list(items)
        if not items:
            return
        run = uuid.uuid4().hex[:8]  # keys unique per run: a cluster may still hold older ones
        futures = self.client.map(
            run_one,
            [fn_path] * len(items),
            [k for k, _ in items],
            [s for _, s in items],
            key=[f"navtuner-episode-{k}-{run}" for k, _ in items],
            pure=False,
        )
        keys = {fut.key: k for fut, (k, _) in zip(futures, items, strict=True)}
        try:
            for fut in as_completed(futures):
                try:
                    out = fut.result()
                except Exception as exc:  # noqa: BLE001 - e.g. KilledWorker: the task's workers died
                    text = str(exc).strip().splitlines()[0] if str(exc).strip() else ""
                    out = worker_lost(keys[fut.key], f"{type(exc).__name__}: {text}"[:300])
                yield out
        finally:
            for fut in futures:
                fut.cancel()

    def close(self) -> None:
        self.client.close()


def make_executor(executor_cfg) -> LocalExecutor | DaskExecutor:
    """The executor of `executor.kind`; a dask one is connected (or fails) here."""
    kind = executor_cfg.kind
    if kind == "local":
        return LocalExecutor(int(executor_cfg.n_jobs), str(executor_cfg.backend))
    if kind == "dask":
        return DaskExecutor(str(executor_cfg.address), float(executor_cfg.connect_timeout))
    raise NavTunerError(f"executor.kind must be local or dask, got {kind!r}")
