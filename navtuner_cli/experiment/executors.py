"""Executors: run episode functions on specs, locally (joblib/loky) or on a dask cluster.

A worker receives the episode function as a dotted "module:function" string and
the spec as a plain dict, so any process can rebuild the episode from data
alone. `run_one` never raises for an episode's own failure: it returns the
traceback, and the parent records it. Results stream back in completion order;
the parent alone writes the ledger.
"""

from __future__ import annotations

import importlib
import os
import time
import traceback
import uuid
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
        raise NavTunerError(f"sweep.episode_fn {path!r}: cannot import {module_name}: {exc}") from None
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


class LocalExecutor:
    """joblib on this machine: loky worker processes, or in-process when n_jobs is 1."""

    def __init__(self, n_jobs: int = 0, backend: str = "loky"):
        if not isinstance(n_jobs, int) or n_jobs < 0:
            raise NavTunerError(f"executor.n_jobs must be >= 0 (0 = all cores), got {n_jobs!r}")
        if backend not in ("loky", "multiprocessing"):
            raise NavTunerError(f"executor.backend must be loky or multiprocessing, got {backend!r}")
        self.n_jobs = n_jobs or (os.cpu_count() or 1)
        self.backend = backend

    def describe(self) -> str:
        return f"local ({self.n_jobs} {'process' if self.n_jobs == 1 else 'processes'})"

    def map(self, fn_path: str, items: Iterable[tuple[str, dict]]) -> Iterator[dict]:
        items = list(items)
        if self.n_jobs == 1 or len(items) <= 1:
            # In-process: no pool start-up, and a debugger or profiler sees the episode.
            for key, spec in items:
                yield run_one(fn_path, key, spec, in_worker=False)
            return
        from joblib import Parallel, delayed, parallel_config

        with parallel_config(backend=self.backend, inner_max_num_threads=1):
            parallel = Parallel(
                n_jobs=min(self.n_jobs, len(items)),
                return_as="generator_unordered",
                batch_size=1,  # each record reaches the ledger as soon as its episode ends
                pre_dispatch="2*n_jobs",
            )
            yield from parallel(delayed(run_one)(fn_path, key, spec) for key, spec in items)

    def close(self) -> None:
        pass


class DaskExecutor:
    """An existing dask.distributed cluster, reached at `address`."""

    def __init__(self, address: str, connect_timeout: float = 10.0):
        if not address:
            raise NavTunerError("executor=dask needs executor.address=tcp://HOST:PORT")
        import logging

        from distributed import Client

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
        try:
            for fut in as_completed(futures):
                yield fut.result()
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
