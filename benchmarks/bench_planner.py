"""Benchmark of the costmap and the global planner in the maze and the office.

A point robot drives along its global plan (0.5 m/s, 5 Hz cycle) while a 60 deg,
128-ray depth scan of the true map (range 5.5 m) reveals the random obstacles and
the maze holes; every scan updates the costmap (timed), and the planner replans
every 1 s and whenever a changed costmap blocks the current path (timed). The
first plan of an episode, which builds the goal's cost-to-go field, is reported
apart. Worlds come from `navtuner_cli.worlds.build` (maze: 200 obstacles; office:
500); `--synthetic` uses stand-in grids of the same size instead.

    python benchmarks/bench_planner.py [--episodes 3] [--json]
"""

from __future__ import annotations

import argparse
import json
import math
import time

import numpy as np
from scipy import ndimage

from navtuner_cli.nav.costmap import Costmap
from navtuner_cli.nav.global_planner import GlobalPlanner, warmup
from navtuner_cli.nav.reference import inflated_blocked
from navtuner_cli.worlds.grid import Grid

ROBOT_RADIUS = 0.177  # [m]
SPEED = 0.5  # [m/s]
CYCLE = 0.2  # [s]
REPLAN_PERIOD = 1.0  # [s]
FOV = math.radians(60.0)
RAYS = 128
RANGE_MAX = 5.5  # [m]


def real_world(name: str, seed: int):
    from navtuner_cli.config import load_spec
    from navtuner_cli.worlds.build import build_world

    spec = load_spec([f"world={name}", "obstacles.fraction=1.0"])
    w = build_world(spec.world, spec.obstacles, seed, spec.robot.radius)
    res = spec.world.resolution
    return (
        w.occupancy(res, obstacles=False),
        w.occupancy(res, obstacles=True),
        w.start,
        w.goal,
        w.placed,
    )


def synthetic_world(name: str, seed: int):
    """Stand-in grids: a 400 x 400 blocky maze at 0.05 m or a 920 x 655 office at 0.1 m."""
    rng = np.random.default_rng(seed)
    if name == "maze":
        res, ny, nx, block = 0.05, 400, 400, 10
        known = np.zeros((ny, nx), dtype=bool)
        blocks = rng.random((40, 40)) < 0.25
        blocks[[0, -1], :] = blocks[:, [0, -1]] = True
        known[:] = np.kron(blocks, np.ones((block, block), dtype=bool))
        true = known.copy()
        inner = np.argwhere(blocks[1:-1, 1:-1]) + 1
        for by, bx in inner[rng.choice(len(inner), len(inner) // 5, replace=False)]:
            true[by * block : (by + 1) * block, bx * block : (bx + 1) * block] = False
        n_obs, r_obs = 200, 0.15
    else:
        res, ny, nx = 0.1, 655, 920
        known = np.zeros((ny, nx), dtype=bool)
        known[[0, -1], :] = known[:, [0, -1]] = True
        for y in range(0, ny, 80):  # room rows with a corridor every other row
            known[y : y + 2, :] = True
        for x in range(0, nx, 60):
            known[:, x : x + 2] = True
        for y in range(0, ny, 80):
            for x in range(0, nx, 60):
                known[y : y + 2, x + 20 : x + 32] = False  # doors
                known[y + 30 : y + 42, x : x + 2] = False
        true = known.copy()
        n_obs, r_obs = 500, 0.15
    iy, ix = np.mgrid[0:ny, 0:nx]
    free = np.argwhere(~inflated_blocked(Grid(true, (0.0, 0.0), res), 1.0))
    for cy, cx in free[rng.choice(len(free), n_obs, replace=False)]:
        true |= (iy - cy) ** 2 + (ix - cx) ** 2 <= (r_obs / res) ** 2
    # Start and goal in the largest free component of the inflated true map
    # that is also free on the known map (the first plan only sees the known map).
    free_both = ~inflated_blocked(Grid(true, (0.0, 0.0), res), ROBOT_RADIUS)
    free_both &= ~inflated_blocked(Grid(known, (0.0, 0.0), res), ROBOT_RADIUS)
    labels, _ = ndimage.label(free_both)
    lab = labels[free[:, 0], free[:, 1]]
    main = np.bincount(lab[lab > 0]).argmax()
    pool = free[lab == main]
    a, b = pool[rng.choice(len(pool), 2, replace=False)]
    g = Grid(known, (0.0, 0.0), res)
    sx, sy = g.cell_to_world(a[0], a[1])
    gx, gy = g.cell_to_world(b[0], b[1])
    return (
        g,
        Grid(true, (0.0, 0.0), res),
        (float(sx), float(sy), 0.0),
        (float(gx), float(gy)),
        n_obs,
    )


def scan(true: Grid, pose):
    """Depth ranges of the true map (no return: RANGE_MAX + 1) and ray angles."""
    angles = np.linspace(-FOV / 2, FOV / 2, RAYS)
    t = np.arange(0.0, RANGE_MAX, true.resolution * 0.4)
    th = pose[2] + angles
    xs = pose[0] + t[None, :] * np.cos(th)[:, None]
    ys = pose[1] + t[None, :] * np.sin(th)[:, None]
    iy, ix = true.world_to_cell(xs, ys)
    inside = true.inside(iy, ix)
    occ = np.ones(xs.shape, dtype=bool)
    occ[inside] = true.data[iy[inside], ix[inside]]
    first = np.where(occ.any(axis=1), occ.argmax(axis=1), -1)
    ranges = np.where(first >= 0, t[np.maximum(first, 0)], RANGE_MAX + 1.0)
    return ranges, angles


def _advance(path, pos, dist):
    """Point `dist` [m] along `path` from its start (the robot), and the heading there."""
    seg = np.diff(path, axis=0)
    lens = np.hypot(seg[:, 0], seg[:, 1])
    cum = np.concatenate([[0.0], np.cumsum(lens)])
    if cum[-1] <= dist:
        return path[-1].copy(), cum[-1]
    i = int(np.searchsorted(cum, dist, side="right") - 1)
    f = (dist - cum[i]) / max(lens[i], 1e-12)
    return path[i] + f * seg[i], dist


def episode(known: Grid, true: Grid, start, goal, max_time: float = 900.0):
    cm = Costmap(known, ROBOT_RADIUS, inflation_radius=0.5, cost_scaling=10.0)
    planner = GlobalPlanner(cm, goal)
    collide = inflated_blocked(true, ROBOT_RADIUS * 0.9)
    pose = np.array([start[0], start[1], start[2]], dtype=float)
    t0 = time.perf_counter()
    plan = planner.plan(pose[:2])
    first_ms = (time.perf_counter() - t0) * 1e3
    replan_ms, update_ms, expanded, events = [], [], [], 0
    last_plan_t = 0.0
    t = 0.0
    while plan is not None and t < max_time:
        if math.hypot(pose[0] - goal[0], pose[1] - goal[1]) < 0.1:
            break
        ranges, angles = scan(true, pose)
        t1 = time.perf_counter()
        changed = cm.update(pose, ranges, angles, RANGE_MAX)
        update_ms.append((time.perf_counter() - t1) * 1e3)
        due = t - last_plan_t >= REPLAN_PERIOD - 1e-9
        blocked = changed and cm.is_blocked(plan.path, start_index=1)
        if due or blocked:
            events += int(blocked and not due)
            t1 = time.perf_counter()
            new = planner.plan(pose[:2])
            replan_ms.append((time.perf_counter() - t1) * 1e3)
            expanded.append(planner.last_expanded)
            last_plan_t = t
            if new is None:
                break
            plan = new
        target, _ = _advance(plan.path, pose[:2], SPEED * CYCLE)
        look, _ = _advance(plan.path, pose[:2], 0.5)
        iy, ix = true.world_to_cell(target[0], target[1])
        if collide[iy, ix]:
            pose[2] += FOV  # about to touch an unseen obstacle: look around instead
        else:
            pose[:2] = target
            if np.hypot(*(look - pose[:2])) > 1e-6:
                pose[2] = math.atan2(look[1] - pose[1], look[0] - pose[0])
        plan.path = np.vstack([pose[:2], plan.path[1:]])
        t += CYCLE
    reached = math.hypot(pose[0] - goal[0], pose[1] - goal[1]) < 0.1
    return dict(
        first_ms=first_ms,
        replan_ms=replan_ms,
        update_ms=update_ms,
        expanded=expanded,
        events=events,
        reached=reached,
        sim_time=t,
        field_builds=planner.field_builds,
        field_repairs=planner.field_repairs,
        cells=int(np.prod(known.shape)),
    )


def _stats(values):
    a = np.asarray(values, dtype=float)
    if a.size == 0:
        return {"median": float("nan"), "p95": float("nan"), "n": 0}
    return {"median": float(np.median(a)), "p95": float(np.percentile(a, 95)), "n": int(a.size)}


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--episodes", type=int, default=3)
    ap.add_argument("--worlds", nargs="+", default=["maze", "office"])
    ap.add_argument("--synthetic", action="store_true", help="stand-in grids, not worlds/")
    ap.add_argument("--json", action="store_true")
    args = ap.parse_args(argv)
    warmup()
    out = {}
    for name in args.worlds:
        runs = []
        for seed in range(args.episodes):
            if args.synthetic:
                known, true, start, goal, placed = synthetic_world(name, seed)
            else:
                known, true, start, goal, placed = real_world(name, seed)
            runs.append(episode(known, true, start, goal))
        out[name] = {
            "grid": list(known.shape[::-1]),
            "resolution": known.resolution,
            "obstacles": placed,
            "source": "synthetic" if args.synthetic else "worlds.build",
            "replan_ms": _stats([v for r in runs for v in r["replan_ms"]]),
            "first_plan_ms": _stats([r["first_ms"] for r in runs]),
            "update_ms": _stats([v for r in runs for v in r["update_ms"]]),
            "expanded": _stats([v for r in runs for v in r["expanded"]]),
            "blocked_replans": sum(r["events"] for r in runs),
            "field_builds": sum(r["field_builds"] for r in runs),
            "field_repairs": sum(r["field_repairs"] for r in runs),
            "reached": sum(r["reached"] for r in runs),
            "episodes": len(runs),
        }
    if args.json:
        print(json.dumps(out, indent=2))
        return
    for name, r in out.items():
        print(
            f"{name}: {r['grid'][0]}x{r['grid'][1]} @ {r['resolution']} m, "
            f"{r['obstacles']} obstacles ({r['source']}), "
            f"{r['reached']}/{r['episodes']} reached"
        )
        for key in ("replan_ms", "first_plan_ms", "update_ms", "expanded"):
            s = r[key]
            print(f"  {key:14s} median {s['median']:9.3f}  p95 {s['p95']:9.3f}  (n={s['n']})")
        print(
            f"  blocked-path replans {r['blocked_replans']}, field builds "
            f"{r['field_builds']}, repairs {r['field_repairs']}"
        )


if __name__ == "__main__":
    main()
