"""Performance figures of the whole stack, measured in one process on one core.

- rtf_full: sim seconds per wall second of full DV episodes (maze, 200 obstacles);
- rtf_floor: the simulator alone on the same worlds: scripted commands, scans at
  the local rate and contact checks every physics step, no planning. It runs on
  each episode's world right after that episode, for a quarter of its sim time
  (at least 6 s), so a change in the host's speed during the run affects both
  figures alike;
- floor_ratio = rtf_full / rtf_floor;
- rtf_planners_free: the same episodes again, with everything but the two planners:
  setup, scans, costmap, egocircle and physics, driven by the commands each
  episode recorded (so the robot takes the same path); floor_ratio_bound =
  rtf_planners_free / rtf_floor is the most floor_ratio that any speed-up of the
  global and local planners alone can reach;
- a breakdown of episode wall time per component;
- global replan time (median, p95) in the maze and the office.

Overrides (Hydra strings, as in every command) apply to every bench episode
after its defining ones, e.g. `robot=dynamic` or `tuner=fixed
tuner.params.max_depth=1.5`.
"""

from __future__ import annotations

import time

import numpy as np

from navtuner_cli.config import load_runnable_spec
from navtuner_cli.errors import NavTunerError
from navtuner_cli.experiment.episode import EpisodeLoop, episode_reference, run_episode, simulate
from navtuner_cli.experiment.executors import limit_threads
from navtuner_cli.nav.navigator import Navigator, NavStep
from navtuner_cli.params import Params
from navtuner_cli.worlds.build import world_from_spec


def floor_run(spec, sim_seconds: float) -> tuple[float, float]:
    """(sim seconds, wall seconds) of the bare simulator loop on the spec's world."""
    from navtuner_cli.sim.simulator import Simulator

    world = world_from_spec(spec)
    sim = Simulator(world, spec.robot, spec.sensor)
    rng = np.random.default_rng(spec.seed)
    sub_steps = max(1, int(round(1.0 / (spec.planner.local_rate * spec.robot.dt))))
    try:
        sim.reset()
        t0 = time.perf_counter()
        simulated = 0.0
        while simulated + sim.time < sim_seconds:
            sim.scan()
            v = float(rng.uniform(0.0, spec.robot.max_v))
            w = float(rng.uniform(-spec.robot.max_w, spec.robot.max_w))
            if sim.step(v, w, sub_steps):  # collided: start over, keep the sim time
                simulated += sim.time
                sim.reset()
        simulated += sim.time
        wall = time.perf_counter() - t0
    finally:
        sim.close()
    return simulated, wall


class _ReplayNavigator(Navigator):
    """The navigator's map work each cycle, then the next recorded command
    instead of planning."""

    commands = iter(())

    def step(self, t, pose, velocity, ranges, angles) -> NavStep:
        self.update_maps(np.asarray(pose, dtype=float), ranges, angles)
        v, w = next(self.commands)
        return NavStep(v, w, None, False, "")


class _ReplayLoop(EpisodeLoop):
    navigator_cls = _ReplayNavigator


def planners_free_run(spec, commands, param_trace) -> tuple[str, float, float]:
    """(outcome, sim seconds, wall seconds) of the spec's episode with its recorded
    (v, w) `commands` in place of the two planners and its recorded `param_trace`
    (`EpisodeResult.param_trace`) in place of the tuner; the setup is the episode's."""

    def params(i: int) -> Params:
        return Params(**{k: v for k, v in param_trace[i].items() if k != "t"})

    wall0 = time.perf_counter()
    world = world_from_spec(spec)
    episode_reference(spec, world)
    loop = _ReplayLoop(spec, world, params(0))
    loop.nav.commands = iter(commands)
    decision = 0
    try:
        while (obs := loop.next_decision()) is not None:
            decision += 1
            loop.apply(params(decision), obs)
    finally:
        loop.close()
    return loop.outcome, loop.time, time.perf_counter() - wall0


def run_bench(
    episodes: int = 10, office_episodes: int = 2, progress=None, overrides: tuple[str, ...] = ()
) -> dict:
    if episodes < 1 or office_episodes < 1:
        raise NavTunerError(
            f"bench needs at least one maze and one office episode, got --episodes {episodes} "
            f"--office {office_episodes}"
        )
    limit_threads()  # one core, as the figures are quoted
    base = ["world=maze", "obstacles.fraction=1.0", "obstacles.rho=1.0", *overrides]
    # Warm up JIT-compiled kernels so compile time is not billed to the first episode.
    run_episode(load_runnable_spec([*base, "seed=9999", "episode.timeout=2"]))

    sim_time = wall = floor_sim = floor_wall = free_wall = 0.0
    timing: dict[str, float] = {}
    replans_maze: list[float] = []
    outcomes: dict[str, int] = {}
    for seed in range(episodes):
        spec = load_runnable_spec([*base, f"seed={seed}"])
        run = simulate(spec)
        r = run.result
        sim_time += r.time
        wall += r.wall_time
        outcomes[r.outcome] = outcomes.get(r.outcome, 0) + 1
        replans_maze += r.extra["replan_ms"]
        for k, v in r.extra["timing"].items():
            timing[k] = timing.get(k, 0.0) + v
        outcome, free_sim, fw = planners_free_run(spec, run.commands, r.param_trace)
        if (outcome, free_sim) != (r.outcome, r.time):
            raise RuntimeError(
                f"seed {seed}: replaying the episode's commands ended in {outcome} at "
                f"{free_sim} s, the episode in {r.outcome} at {r.time} s"
            )
        free_wall += fw
        fs, fw = floor_run(spec, sim_seconds=max(6.0, r.time / 4))
        floor_sim += fs
        floor_wall += fw
        if progress:
            progress(seed + 1, episodes + office_episodes)
    floor = floor_sim / floor_wall

    replans_office: list[float] = []
    for seed in range(office_episodes):
        r = run_episode(
            load_runnable_spec(
                ["world=office", "obstacles.fraction=0.5", "episode.timeout=60", *overrides]
                + [f"seed={seed}"]
            )
        )
        replans_office += r.extra["replan_ms"]
        if progress:
            progress(episodes + seed + 1, episodes + office_episodes)

    rtf_full = sim_time / wall
    total = timing.pop("wall", wall)
    breakdown = {k: v / total for k, v in sorted(timing.items())}
    breakdown["other"] = max(0.0, 1.0 - sum(breakdown.values()))
    return {
        "episodes": episodes,
        "overrides": list(overrides),
        "outcomes": outcomes,
        "sim_seconds": sim_time,
        "wall_seconds": wall,
        "rtf_full": rtf_full,
        "rtf_floor": floor,
        "floor_ratio": rtf_full / floor,
        "rtf_planners_free": sim_time / free_wall,
        "floor_ratio_bound": sim_time / free_wall / floor,
        "breakdown": breakdown,
        "replan_ms_median_maze": float(np.median(replans_maze)),
        "replan_ms_p95_maze": float(np.percentile(replans_maze, 95)),
        "replan_ms_median_office": float(np.median(replans_office)),
        "replan_ms_p95_office": float(np.percentile(replans_office, 95)),
    }
