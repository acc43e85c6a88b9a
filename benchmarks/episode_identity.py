"""Episode fingerprints: check that a speed-up leaves every episode bit for bit the same.

    python benchmarks/episode_identity.py record FILE.json [--jobs 2]
        Runs the fixed case list below with the current code and writes each
        episode's outcome, path length, time, replans, l_min, SPL, parameter
        trace, driven path, final pose and reference path.

    python benchmarks/episode_identity.py check FILE.json [--jobs 2]
        Runs the same cases again and compares every field with == (floats
        round-trip exactly through JSON). Prints each difference; exit 1 if any.

Record before an optimisation, check after it. The cases cover maze clutter
at three densities, the empty maze, office, campus, non-uniform density,
non-default fixed parameters, the no-progress cut-off and the dynamic robot
(37 episodes, 13-45 s on 2 cores, depending on the load).
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

FIELDS = ("outcome", "path_length", "time", "replans", "l_min", "spl", "param_trace", "path")


def cases() -> list[list[str]]:
    out = []
    for rho in (0.75, 1.0, 1.5):
        for s in range(6):
            out.append(
                ["world=maze", "obstacles.fraction=1.0", f"obstacles.rho={rho}", f"seed={s}"]
            )
    out += [["world=maze", f"seed={s}"] for s in range(4)]
    out += [
        ["world=office", "obstacles.fraction=0.5", "episode.timeout=60", f"seed={s}"]
        for s in range(3)
    ]
    out.append(["world=campus", "seed=0"])
    out += [
        ["world=maze", "obstacles=nonuniform", "obstacles.fraction=1.0", f"seed={s}"]
        for s in range(4)
    ]
    fast = ["tuner.params.max_depth=5.5", "tuner.params.planner_frequency=0.25"]
    out += [["world=maze", "obstacles.fraction=1.0", f"seed={s}", *fast] for s in range(2)]
    out.append(
        ["world=maze", "obstacles.fraction=1.0", "seed=3",
         "tuner.params.max_depth=1.5", "tuner.params.planner_frequency=0.0625"]
    )  # fmt: skip
    sel = [
        "tuner.params.selection_cost_hysteresis=1.4",
        "tuner.params.selection_prefer_initial_plan=0.25",
    ]
    out.append(
        [
            "world=maze",
            "obstacles.fraction=1.0",
            "seed=1",
            *sel,
            "tuner.params.switching_blocking_period=2.0",
        ]
    )
    out.append(
        ["world=maze", "obstacles.fraction=1.0", "obstacles.rho=0.75", "seed=2",
         "tuner.params.inflation_dist=0.6", "tuner.params.feasibility_check_no_poses=15",
         "tuner.params.selection_cost_hysteresis=0.5", "tuner.params.switching_blocking_period=1.0"]
    )  # fmt: skip
    out.append(["world=maze", "obstacles.fraction=1.0", "seed=4", "episode.no_progress_timeout=20"])
    out.append(
        ["world=maze", "obstacles.fraction=1.0", "seed=5", "robot=dynamic", "episode.timeout=20"]
    )
    return out


def fingerprint(overrides: list[str]) -> dict:
    from navtuner_cli.config import load_spec
    from navtuner_cli.experiment.episode import simulate
    from navtuner_cli.experiment.executors import limit_threads

    limit_threads()
    run = simulate(load_spec([*overrides, "episode.record_trace=true"]))
    out = {k: getattr(run.result, k) for k in FIELDS}
    out["final_pose"] = [float(v) for v in run.final_pose]
    out["reference"] = [[float(x), float(y)] for x, y in run.reference]
    return json.loads(json.dumps(out))  # the form a recorded file reads back as


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawTextHelpFormatter)
    ap.add_argument("mode", choices=["record", "check"])
    ap.add_argument("file", type=Path)
    ap.add_argument("--jobs", type=int, default=2)
    a = ap.parse_args()
    from joblib import Parallel, delayed

    cs = cases()
    if a.mode == "check" and not a.file.is_file():
        sys.exit(f"error: {a.file} does not exist; record it first")
    t0 = time.perf_counter()
    got = Parallel(n_jobs=a.jobs)(delayed(fingerprint)(c) for c in cs)
    print(f"{len(cs)} episodes in {time.perf_counter() - t0:.1f} s")
    if a.mode == "record":
        a.file.write_text(json.dumps({"cases": cs, "episodes": got}))
        print(f"recorded {a.file}")
        return
    ref = json.loads(a.file.read_text())
    if ref["cases"] != cs:
        sys.exit(f"error: {a.file} was recorded for another case list")
    bad = 0
    for case, new, old in zip(cs, got, ref["episodes"], strict=True):
        for k in old:
            if new[k] != old[k]:
                bad += 1
                print(f"DIFF {' '.join(case)}: {k}: {str(new[k])[:80]} != {str(old[k])[:80]}")
    print("identical" if not bad else f"{bad} differences")
    sys.exit(1 if bad else 0)


if __name__ == "__main__":
    main()
