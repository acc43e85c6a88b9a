"""Sweep throughput: episodes per second of one fixed sweep with n_jobs=1 and n_jobs=2.

    python benchmarks/bench_sweep.py [--seeds 12] [--timeout 30] [--repeats 3] [--json]

The sweep: maze, obstacle fractions 0.25 and 0.5, `--seeds` seeds each, real
episodes (`navtuner_cli.experiment.episode:run_episode`, or `--episode-fn`) with
`episode.timeout` = `--timeout` sim seconds. Both runs go through the whole
engine (grid composition, workers, ledger writes) into fresh temporary runs
directories, in this one process. A two-episode warm-up per mode first pays
the one-off costs (imports, numba JIT, loky worker start) outside the timing;
those are reported separately as `warmup_s`. The timed runs alternate
n_jobs=1 and n_jobs=2 `--repeats` times; the speedup compares the best rate of
each mode (and, printed too, the medians): on a machine shared with other work,
the best run is the one least disturbed.
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import tempfile
import time

from navtuner_cli.experiment.sweep import run_sweep


def _sweep(runs: str, name: str, n_jobs: int, seeds: int, timeout: float, fn: str, start: int):
    overrides = [
        f"paths.runs_dir={runs}",
        f"sweep.name={name}",
        "sweep.axes={world: [maze], obstacles.fraction: [0.25, 0.5]}",
        f"sweep.seeds={seeds}",
        f"sweep.seed_start={start}",
        f"episode.timeout={timeout}",
        f"sweep.episode_fn={fn}",
        f"executor.n_jobs={n_jobs}",
    ]
    t0 = time.perf_counter()
    report = run_sweep(overrides, quiet=True)
    elapsed = time.perf_counter() - t0
    if report.errors:
        raise SystemExit(f"{report.errors} episodes raised; see {report.run_dir}/sweep.log")
    return report, elapsed


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seeds", type=int, default=12, help="seeds per cell (2 cells)")
    ap.add_argument("--timeout", type=float, default=30.0, help="episode.timeout [s of sim]")
    ap.add_argument("--repeats", type=int, default=3, help="timed runs per mode, interleaved")
    ap.add_argument("--episode-fn", default="navtuner_cli.experiment.episode:run_episode")
    ap.add_argument("--json", action="store_true", help="print one JSON object")
    args = ap.parse_args()

    rows = {1: {"runs": []}, 2: {"runs": []}}
    with tempfile.TemporaryDirectory() as tmp:
        for n_jobs in (1, 2):
            w0 = time.perf_counter()
            # Warm-up seeds lie outside the timed ones, so nothing timed is resumed.
            _sweep(tmp, f"warm{n_jobs}", n_jobs, 1, args.timeout, args.episode_fn, 10_000)
            rows[n_jobs]["warmup_s"] = round(time.perf_counter() - w0, 3)
        # Alternate the modes so a change in the machine's load hits both alike.
        for rep in range(args.repeats):
            for n_jobs in (1, 2):
                report, elapsed = _sweep(tmp, f"bench{n_jobs}_{rep}", n_jobs, args.seeds,
                                         args.timeout, args.episode_fn, 0)
                rows[n_jobs]["episodes"] = report.ran
                rows[n_jobs]["runs"].append(round(report.ran / elapsed, 3))
    for row in rows.values():
        row["episodes_per_s"] = max(row["runs"])
        row["median_episodes_per_s"] = round(statistics.median(row["runs"]), 3)
    speedup = rows[2]["episodes_per_s"] / rows[1]["episodes_per_s"]
    out = {
        "cpu_count": os.cpu_count(),
        "load_avg_1min": round(os.getloadavg()[0], 2),
        "episode_fn": args.episode_fn,
        "n_jobs_1": rows[1],
        "n_jobs_2": rows[2],
        "speedup": round(speedup, 3),
        "target": 1.8,
    }
    if args.json:
        print(json.dumps(out))
        return
    print(f"episode fn: {args.episode_fn}  ({os.cpu_count()} cores, load {out['load_avg_1min']})")
    for n in (1, 2):
        r = rows[n]
        print(f"n_jobs={n}: {r['episodes']} episodes, best {r['episodes_per_s']:.2f} episodes/s,"
              f" median {r['median_episodes_per_s']:.2f} (runs {r['runs']}; warm-up"
              f" {r['warmup_s']:.2f} s)")
    median = rows[2]["median_episodes_per_s"] / rows[1]["median_episodes_per_s"]
    print(f"speedup n_jobs=2 / n_jobs=1: {speedup:.2f}x best, {median:.2f}x median"
          " (target >= 1.8x)")


if __name__ == "__main__":
    main()
