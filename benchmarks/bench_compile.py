"""The first-run kernel compile, one core against several: what a fresh install pays
before its first sweep moves.

    python benchmarks/bench_compile.py [--workers 2] [--repeats 1]

Each measurement is a fresh Python process with an empty numba cache of its own
(NUMBA_CACHE_DIR in a temporary folder): `serial` runs the compile episode
(`experiment.kernels.compile_episode`), compiling every kernel on first use, one
after the other; `parallel` first compiles the listed kernels
(navtuner_cli/experiment/kernels.json) in `--workers` processes, callees first,
then runs the same episode, which loads them.
Both are run side by side `--repeats` times, alternating, and the ratio of their
medians printed.
"""

from __future__ import annotations

import argparse
import os
import statistics
import subprocess
import sys
import tempfile
import time

SERIAL = "from navtuner_cli.experiment.kernels import compile_episode; compile_episode()"
PARALLEL = (
    "from navtuner_cli.experiment import kernels as KC; assert KC.compile_all({w}); "
    "from navtuner_cli.experiment.kernels import compile_episode; compile_episode()"
)


def timed(code: str) -> float:
    with tempfile.TemporaryDirectory() as cache:
        env = {**os.environ, "NUMBA_CACHE_DIR": cache}
        t0 = time.perf_counter()
        subprocess.run([sys.executable, "-c", code], env=env, check=True)
        return time.perf_counter() - t0


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--repeats", type=int, default=1)
    a = ap.parse_args()
    serial, parallel = [], []
    for _ in range(a.repeats):
        serial.append(timed(SERIAL))
        parallel.append(timed(PARALLEL.format(w=a.workers)))
        print(f"serial {serial[-1]:.1f} s, parallel ({a.workers} workers) {parallel[-1]:.1f} s",
              flush=True)  # fmt: skip
    s, p = statistics.median(serial), statistics.median(parallel)
    print(f"median: serial {s:.1f} s, parallel {p:.1f} s, ratio {s / p:.2f}x "
          f"(cores here: {os.cpu_count()})")  # fmt: skip


if __name__ == "__main__":
    main()
