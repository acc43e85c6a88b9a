"""One episode end to end: spec in, `EpisodeResult` out.

The loop, in sim time: every local period (1 / planner.local_rate = 0.2 s) take a
depth scan, run the navigator and hold its (v, w) for the period's physics
steps; every `episode.tuner_period` (2 s, first call at 2 s) ask the tuner for
parameters and apply them. It ends on success (within planner.goal_tolerance of
the goal), collision (contact), stuck (no progress for
`episode.no_progress_timeout` s, when enabled) or timeout (`episode.timeout` s).
Everything is rebuilt from the spec, so any process gives the same result.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field

import numpy as np

from navtuner_cli.experiment.result import EpisodeResult
from navtuner_cli.nav.navigator import Navigator
from navtuner_cli.nav.reference import reference_path
from navtuner_cli.spec import EpisodeSpec
from navtuner_cli.tuners.base import OBS_RANGE, Observation, Tuner, TunerContext
from navtuner_cli.tuners.fixed import planner_params
from navtuner_cli.worlds.build import world_from_spec

# Progress needed to reset the no-progress clock [m].
PROGRESS_STEP = 0.5


@dataclass
class Snapshot:
    """What the local planner saw and chose at one moment (for plots)."""

    t: float
    pose: np.ndarray
    candidates: list
    selected: int
    gap_points: np.ndarray  # (G, 2) world-frame gap goals
    global_path: np.ndarray | None


@dataclass
class EpisodeRun:
    """Full detail of an episode, beyond the ledger's `EpisodeResult`."""

    result: EpisodeResult
    world: object
    reference: np.ndarray
    snapshots: list[Snapshot] = field(default_factory=list)
    samples: list[dict] = field(default_factory=list)  # tuner observations, if recorded


def run_episode(spec: EpisodeSpec, tuner: Tuner | None = None) -> EpisodeResult:
    """Run one episode; the result the ledger stores."""
    return simulate(spec, tuner).result


def simulate(
    spec: EpisodeSpec,
    tuner: Tuner | None = None,
    snapshot_times: tuple[float, ...] = (),
    record_samples: bool = False,
) -> EpisodeRun:
    """Run one episode and keep the detail: snapshots for plots, tuner samples for learning."""
    from navtuner_cli.sim.simulator import Simulator
    from navtuner_cli.tuners.registry import make_tuner

    wall0 = time.perf_counter()
    world = world_from_spec(spec)
    res = spec.world.resolution
    true_grid = world.occupancy(res, obstacles=True)
    known_grid = world.occupancy(res, obstacles=False)
    ref_path, l_min = reference_path(true_grid, world.start[:2], world.goal, spec.robot.radius)

    rng = np.random.default_rng(np.random.SeedSequence([spec.seed, 0x7E7E]))
    tuner = tuner if tuner is not None else make_tuner(spec.tuner)
    base = planner_params(spec.planner)
    params = tuner.reset(
        TunerContext(spec=spec, world=world, params=base, rng=rng, reference=ref_path, l_min=l_min)
    )

    sim = Simulator(world, spec.robot, spec.sensor)
    try:
        sim.reset()
        nav = Navigator(known_grid, world.goal, spec.planner, spec.robot, params, spec.sensor.range_max)
        run = _loop(spec, world, sim, nav, tuner, params, snapshot_times, record_samples)
    finally:
        sim.close()

    outcome, t_end, length, trace, path, timings = run["outcome"], run["t"], run["length"], run["trace"], run["path"], run["timing"]
    spl = 0.0
    if outcome == "success" and math.isfinite(l_min) and l_min > 0:
        spl = l_min / max(length, l_min)
    timings["wall"] = time.perf_counter() - wall0
    result = EpisodeResult(
        outcome=outcome,
        path_length=float(length),
        time=float(t_end),
        l_min=float(l_min),
        spl=float(spl),
        replans=int(nav.replans),
        wall_time=float(timings["wall"]),
        world=spec.world.name,
        seed=int(spec.seed),
        tuner=spec.tuner.name,
        start=[float(v) for v in world.start],
        goal=[float(v) for v in world.goal],
        obstacles_requested=int(world.requested),
        obstacles_placed=int(world.placed),
        param_trace=trace,
        path=path if spec.episode.record_trace else [],
        extra={"timing": timings, "replan_ms": [1e3 * d for d in nav.timers.replans]},
    )
    return EpisodeRun(result, world, ref_path, run["snapshots"], run["samples"])


def _loop(spec, world, sim, nav, tuner, params, snapshot_times, record_samples) -> dict:
    dt = spec.robot.dt
    local_period = 1.0 / spec.planner.local_rate
    sub_steps = max(1, int(round(local_period / dt)))
    cycles_per_tuner = max(1, int(round(spec.episode.tuner_period / (sub_steps * dt))))
    max_cycles = int(math.ceil(spec.episode.timeout / (sub_steps * dt)))
    goal = np.asarray(world.goal, dtype=float)
    tol = spec.planner.goal_tolerance
    stuck_after = spec.episode.no_progress_timeout

    trace = [{"t": 0.0, **params.as_dict()}]
    path = [[0.0, float(sim.pose[0]), float(sim.pose[1])]]
    snapshots, samples = [], []
    pending_snaps = sorted(snapshot_times)
    timing = {"sensing": 0.0, "physics": 0.0, "tuner": 0.0}
    length = 0.0
    best_dist = np.inf
    last_progress_t = 0.0
    outcome = "timeout"

    for cycle in range(max_cycles):
        t = sim.time
        if cycle > 0 and cycle % cycles_per_tuner == 0:
            k0 = time.perf_counter()
            obs = Observation(
                t=t,
                pose=sim.pose.copy(),
                egocircle=nav.egocircle.observation(),
                scan=last_scan,
                params=nav.params,
            )
            new = tuner.act(obs)
            timing["tuner"] += time.perf_counter() - k0
            if record_samples:
                samples.append({"t": t, "egocircle": obs.egocircle, "scan": last_scan, "params": nav.params, "pose": obs.pose})
            if new != nav.params:
                nav.set_params(new)
            trace.append({"t": round(t, 6), **new.as_dict()})

        s0 = time.perf_counter()
        last_scan = sim.scan()
        timing["sensing"] += time.perf_counter() - s0
        step = nav.step(t, sim.pose, sim.velocity, last_scan, sim.scan_angles)
        if pending_snaps and t >= pending_snaps[0]:
            pending_snaps.pop(0)
            snapshots.append(_snapshot(t, sim.pose, step, nav))

        p0 = time.perf_counter()
        ended = False
        for _ in range(sub_steps):
            prev = sim.pose[:2].copy()
            collided = sim.step(step.v, step.w, 1)
            xy = sim.pose[:2]
            length += float(np.hypot(*(xy - prev)))
            if collided:
                outcome, ended = "collision", True
                break
            if np.hypot(*(xy - goal)) <= tol:
                outcome, ended = "success", True
                break
        timing["physics"] += time.perf_counter() - p0
        path.append([round(sim.time, 6), float(sim.pose[0]), float(sim.pose[1])])
        if ended:
            break
        if stuck_after > 0:
            # Progress = the navigation function (cost to the goal around known
            # obstacles) falling, so a detour the maze forces counts as progress.
            dist = float(nav.global_planner.cost_to_go(sim.pose[:2])[0])
            if not np.isfinite(dist):
                dist = best_dist
            if dist < best_dist - PROGRESS_STEP:
                best_dist, last_progress_t = dist, sim.time
        if stuck_after > 0 and sim.time - last_progress_t >= stuck_after:
            outcome = "stuck"
            break

    timing.update({k: v for k, v in nav.timers.total.items()})
    return {
        "outcome": outcome,
        "t": sim.time,
        "length": length,
        "trace": trace,
        "path": path,
        "snapshots": snapshots,
        "samples": samples,
        "timing": timing,
    }


def _snapshot(t, pose, step, nav) -> Snapshot:
    c, s = math.cos(pose[2]), math.sin(pose[2])
    goals = np.array([g.goal for g in step.local.gaps]).reshape(-1, 2)
    gap_world = goals @ np.array([[c, s], [-s, c]]) + pose[:2]
    return Snapshot(
        t=float(t),
        pose=np.asarray(pose, dtype=float).copy(),
        candidates=[np.asarray(cand).copy() for cand in step.local.candidates],
        selected=int(step.local.selected),
        gap_points=gap_world,
        global_path=None if nav.path is None else nav.path.copy(),
    )
