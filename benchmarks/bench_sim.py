"""Cost of the pybullet simulator layer in the maze with 200 obstacles.

Measures, on one thread:
- ms per scan at the default ray count and at 640 rays;
- us per kinematic step (robot.dt = 0.02 s), stepping one step per call;
- the simulator "floor": 50 steps + 5 scans with contact checks per simulated
  second, in ms per simulated second and as a real-time factor.

The maze comes from `navtuner_cli.worlds.build.build_world` when that is
importable, otherwise from a stand-in generator below (7x7 recursive-backtracker
maze upsampled to 0.5 m blocks in a 20 m room, 200 cylinders r = 0.15 m at
rho = 0.75 m). The robot drives a random smooth walk and respawns at a free
pose after a collision.

    python benchmarks/bench_sim.py [--json] [--seconds 200] [--seed 0]
"""

from __future__ import annotations

import argparse
import json
import math
import time

import numpy as np

from navtuner_cli.sim.simulator import Simulator
from navtuner_cli.spec import ObstacleSpec, RobotSpec, SensorSpec, WorldSpec
from navtuner_cli.worlds.base import Obstacle, World


def standin_maze(seed: int = 0, n_obstacles: int = 200, rho: float = 0.75) -> World:
    """A maze-like world: block walls on a 40 x 40 grid plus cylinder obstacles."""
    rng = np.random.default_rng(seed)
    size, block, cells = 20.0, 0.5, 7
    nb = int(round(size / block))
    lines = np.round(np.arange(cells + 1) * (nb - 1) / cells).astype(int)
    occ = np.zeros((nb, nb), dtype=bool)
    occ[0, :] = occ[-1, :] = occ[:, 0] = occ[:, -1] = True
    right = np.ones((cells, cells), dtype=bool)
    up = np.ones((cells, cells), dtype=bool)
    seen = np.zeros((cells, cells), dtype=bool)
    stack = [(0, 0)]
    seen[0, 0] = True
    while stack:
        cx, cy = stack[-1]
        nbrs = [
            (cx + dx, cy + dy)
            for dx, dy in ((1, 0), (-1, 0), (0, 1), (0, -1))
            if 0 <= cx + dx < cells and 0 <= cy + dy < cells and not seen[cx + dx, cy + dy]
        ]
        if not nbrs:
            stack.pop()
            continue
        nx, ny = nbrs[rng.integers(len(nbrs))]
        if nx != cx:
            right[min(cx, nx), cy] = False
        else:
            up[cx, min(cy, ny)] = False
        seen[nx, ny] = True
        stack.append((nx, ny))
    for cx in range(cells):
        for cy in range(cells):
            if right[cx, cy] and cx < cells - 1:
                occ[lines[cy] : lines[cy + 1] + 1, lines[cx + 1]] = True
            if up[cx, cy] and cy < cells - 1:
                occ[lines[cy + 1], lines[cx] : lines[cx + 1] + 1] = True
    iy, ix = np.nonzero(occ)
    h = size / 2
    walls = np.column_stack(
        [ix * block - h, iy * block - h, (ix + 1) * block - h, (iy + 1) * block - h]
    ).astype(float)
    obstacles: list[Obstacle] = []
    for _ in range(100_000):
        if len(obstacles) >= n_obstacles:
            break
        x, y = rng.uniform(-h + 0.5, h - 0.5, 2)
        bi, bj = int((x + h) / block), int((y + h) / block)
        if occ[max(bj - 1, 0) : bj + 2, max(bi - 1, 0) : bi + 2].any():
            continue
        if any((o.x - x) ** 2 + (o.y - y) ** 2 < rho**2 for o in obstacles):
            continue
        obstacles.append(Obstacle("cylinder_r015", float(x), float(y), 0.30))
    return World(
        "standin_maze", (-h, -h, h, h), walls, obstacles, (0.0, 0.0, 0.0), (5.0, 5.0),
        seed, n_obstacles, len(obstacles),
    )  # fmt: skip


def maze_world(seed: int) -> tuple[World, str]:
    try:
        from navtuner_cli.worlds.build import build_world
    except ImportError:
        return standin_maze(seed), "stand-in maze (navtuner_cli.worlds.build not importable)"
    world = build_world(WorldSpec(name="maze"), ObstacleSpec(count=200, rho=0.75), seed)
    return world, "build_world(maze, 200 obstacles, rho=0.75)"


def free_pose(sim: Simulator, rng: np.random.Generator) -> tuple[float, float, float]:
    b = sim.world.bounds
    while True:
        x, y = rng.uniform(b[0], b[2]), rng.uniform(b[1], b[3])
        if sim.clearance.at(x, y) > sim.robot.radius + 0.1:
            return x, y, rng.uniform(-math.pi, math.pi)


def bench_scan(sim: Simulator, rng: np.random.Generator, n: int = 400) -> float:
    poses = [free_pose(sim, rng) for _ in range(n)]
    t = 0.0
    for pose in poses:
        sim.reset(pose)
        t0 = time.perf_counter()
        sim.scan()
        t += time.perf_counter() - t0
    return t / n * 1e3


def bench_floor(sim: Simulator, rng: np.random.Generator, seconds: float) -> dict:
    """Random smooth walk: 5 commands per sim second, each held for 10 one-step calls."""
    sim.reset(free_pose(sim, rng))
    queries0 = sim.contact_queries
    collisions = 0
    steps = int(round(1.0 / sim.robot.dt))
    scans = 5
    per_cmd = steps // scans
    w = 0.0
    t_step = t_scan = 0.0
    for _ in range(int(seconds)):
        for _ in range(scans):
            w = float(np.clip(w + rng.normal(0.0, 0.5), -1.0, 1.0))
            t0 = time.perf_counter()
            for _ in range(per_cmd):
                if sim.step(0.5, w):
                    break
            t1 = time.perf_counter()
            sim.scan()
            t2 = time.perf_counter()
            t_step += t1 - t0
            t_scan += t2 - t1
            if sim.collided:
                collisions += 1
                sim.reset(free_pose(sim, rng))
    n_steps = seconds * steps
    return {
        "floor_ms_per_sim_s": (t_step + t_scan) / seconds * 1e3,
        "floor_rtf": seconds / (t_step + t_scan),
        "step_us": t_step / n_steps * 1e6,
        "scan_ms_in_walk": t_scan / (seconds * scans) * 1e3,
        "contact_queries_per_sim_s": (sim.contact_queries - queries0) / seconds,
        "collisions": collisions,
    }


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--json", action="store_true", help="print one JSON object")
    ap.add_argument("--seconds", type=float, default=200.0, help="simulated seconds of walk")
    ap.add_argument("--seed", type=int, default=0)
    args = ap.parse_args()

    world, source = maze_world(args.seed)
    rng = np.random.default_rng(args.seed)
    robot, sensor = RobotSpec(), SensorSpec()
    t0 = time.perf_counter()
    sim = Simulator(world, robot, sensor)
    build_s = time.perf_counter() - t0
    out = {
        "world": source,
        "wall_rects": len(sim.rects),
        "obstacles": len(world.obstacles),
        "build_ms": build_s * 1e3,
        "default_rays": sensor.rays,
        "scan_ms_default": bench_scan(sim, rng),
    }
    out.update(bench_floor(sim, rng, args.seconds))
    sim.close()
    with Simulator(world, robot, SensorSpec(rays=640)) as sim640:
        out["scan_ms_640"] = bench_scan(sim640, rng)
    with Simulator(world, RobotSpec(mode="dynamic"), sensor) as dyn:
        dyn.reset(free_pose(dyn, rng))
        n = 0
        t0 = time.perf_counter()
        while n < 500:
            n += 1
            if dyn.step(0.3, 0.3):
                dyn.reset(free_pose(dyn, rng))
        out["step_us_dynamic"] = (time.perf_counter() - t0) / n * 1e6
    if args.json:
        print(json.dumps(out, indent=2))
        return
    print(
        f"world: {out['world']}: {out['wall_rects']} wall rectangles, {out['obstacles']} obstacles"
    )
    print(f"build                      {out['build_ms']:8.2f} ms")
    print(f"scan, {sensor.rays} rays              {out['scan_ms_default']:8.3f} ms")
    print(f"scan, 640 rays             {out['scan_ms_640']:8.3f} ms")
    print(f"step (kinematic, 1/call)   {out['step_us']:8.2f} us")
    print(f"step (dynamic, 1/call)     {out['step_us_dynamic']:8.2f} us")
    print(
        f"floor (50 steps + 5 scans) {out['floor_ms_per_sim_s']:8.3f} ms per sim s"
        f"  = {out['floor_rtf']:.0f}x real time"
    )
    print(
        f"contact queries            {out['contact_queries_per_sim_s']:8.2f} per sim s"
        f"  ({out['collisions']} collisions)"
    )


if __name__ == "__main__":
    main()
