"""Benchmark of the local planning cycle: egocircle update and LocalPlanner.plan() times
on a synthetic cluttered scene (random r = 0.15 m cylinders around the robot).

    python benchmarks/bench_local.py [--json] [--cycles N] [--obstacles K] [--seed S]
"""

from __future__ import annotations

import argparse
import json
import time

import numpy as np

from navtuner_cli.nav.egocircle import EgoCircle
from navtuner_cli.nav.local_planner import LocalPlanner
from navtuner_cli.nav.synthetic import cylinder_scan
from navtuner_cli.params import Params
from navtuner_cli.spec import PlannerSpec, RobotSpec, SensorSpec


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--json", action="store_true")
    ap.add_argument("--cycles", type=int, default=300)
    ap.add_argument("--obstacles", type=int, default=60)
    ap.add_argument("--seed", type=int, default=0)
    args = ap.parse_args()
    rng = np.random.default_rng(args.seed)
    sensor, robot, spec = SensorSpec(), RobotSpec(), PlannerSpec()
    obs = []
    while len(obs) < args.obstacles:
        x, y = rng.uniform(-6, 6, 2)
        if np.hypot(x, y) > 0.6 and all(np.hypot(x - a, y - b) > 0.75 for a, b, _ in obs):
            obs.append((x, y, 0.15))
    fov = np.deg2rad(sensor.fov_deg)
    angles = -0.5 * fov + (np.arange(sensor.rays) + 0.5) * (fov / sensor.rays)
    eg = EgoCircle(spec.egocircle_bins, sensor.range_max, spec.egocircle_points_per_bin)
    lp = LocalPlanner(spec, robot, Params())
    goal = np.array([8.0, 0.0])
    path = np.linspace([0.0, 0.0], goal, 160)
    upd, pln, ncand = [], [], []
    for k in range(args.cycles + 5):
        # the robot spins slowly in place so that memory, FOV and candidates all change
        pose = np.array([0.0, 0.0, 0.05 * k])
        scan = cylinder_scan(pose, obs, angles, sensor.range_max)
        t0 = time.perf_counter()
        eg.update(pose, scan, angles, sensor.range_max)
        t1 = time.perf_counter()
        res = lp.plan(0.2 * k, pose, np.array([0.2, 0.0]), eg, path, goal)
        t2 = time.perf_counter()
        if k >= 5:  # the first cycles include the JIT compilation / cache load
            upd.append(t1 - t0)
            pln.append(t2 - t1)
            ncand.append(len(res.candidates))
    out = {
        "cycles": args.cycles,
        "obstacles": args.obstacles,
        "egocircle_update_ms_median": 1e3 * float(np.median(upd)),
        "plan_ms_median": 1e3 * float(np.median(pln)),
        "plan_ms_p90": 1e3 * float(np.percentile(pln, 90)),
        "candidates_mean": float(np.mean(ncand)),
    }
    if args.json:
        print(json.dumps(out))
    else:
        for k, v in out.items():
            print(f"{k:28s} {v:.3f}" if isinstance(v, float) else f"{k:28s} {v}")


if __name__ == "__main__":
    main()
