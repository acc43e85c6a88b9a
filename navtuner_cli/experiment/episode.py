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

import dataclasses
import json
import math
import time
from collections import OrderedDict
from dataclasses import dataclass, field

import numpy as np

from navtuner_cli.experiment.result import EpisodeResult
from navtuner_cli.nav.navigator import Navigator
from navtuner_cli.nav.reference import reference_path
from navtuner_cli.params import Params, planner_params
from navtuner_cli.spec import EpisodeSpec
from navtuner_cli.tuners.base import Observation, Tuner, TunerContext
from navtuner_cli.worlds import barn
from navtuner_cli.worlds.base import World
from navtuner_cli.worlds.build import world_from_spec
from navtuner_cli.worlds.difficulty import measure

# Progress needed to reset the no-progress clock [m].
PROGRESS_STEP = 0.5
# Worlds kept per process (`episode_world`): a sweep runs every tuner of a cell on
# the same seeds, and runs the episodes of one world one after the other.
WORLD_CACHE_SIZE = 64


@dataclass
class Snapshot:
    """What the local planner saw and chose at one moment (for plots)."""

    t: float
    pose: np.ndarray
    candidates: list
    selected: int
    gap_points: np.ndarray  # (G, 2) world-frame gap goals
    global_path: np.ndarray | None
    # Egocircle points within d_LA, (M, 2) world frame [m]; gap sides, (G, 2, 2)
    # world frame [m] (right then left side point of each gap); the parameters in force.
    ego_points: np.ndarray = field(default_factory=lambda: np.zeros((0, 2)))
    gap_sides: np.ndarray = field(default_factory=lambda: np.zeros((0, 2, 2)))
    params: dict = field(default_factory=dict)


@dataclass
class EpisodeRun:
    """Full detail of an episode, beyond the ledger's `EpisodeResult`."""

    result: EpisodeResult
    world: object
    reference: np.ndarray
    snapshots: list[Snapshot] = field(default_factory=list)
    samples: list[dict] = field(default_factory=list)  # tuner observations, if recorded
    final_pose: np.ndarray | None = None  # x, y [m], yaw [rad] where the episode ended
    commands: list = field(default_factory=list)  # (v, w) of every local cycle, in order
    frames: list[Snapshot] = field(default_factory=list)  # animation frames, if recorded


def run_episode(spec: EpisodeSpec, tuner: Tuner | None = None) -> EpisodeResult:
    """Run one episode; the result the ledger stores."""
    return simulate(spec, tuner).result


def simulate(
    spec: EpisodeSpec,
    tuner: Tuner | None = None,
    snapshot_times: tuple[float, ...] = (),
    record_samples: bool = False,
    frame_every: int = 0,
) -> EpisodeRun:
    """Run one episode and keep the detail: snapshots for plots (at `snapshot_times`),
    animation frames (every `frame_every`-th local cycle from the first, when
    positive), tuner samples for learning."""
    from navtuner_cli.tuners.registry import make_tuner

    wall0 = time.perf_counter()
    setup = episode_world(spec)
    world, ref_path, l_min = setup.world, setup.ref_path, setup.l_min
    rng = np.random.default_rng(np.random.SeedSequence([spec.seed, 0x7E7E]))
    tuner = tuner if tuner is not None else make_tuner(spec.tuner)
    base = planner_params(spec.planner)
    params = tuner.reset(
        TunerContext(spec=spec, world=world, params=base, rng=rng, reference=ref_path, l_min=l_min)
    )

    loop = EpisodeLoop(spec, world, params, snapshot_times, record_samples, frame_every)
    try:
        while (obs := loop.next_decision()) is not None:
            k0 = time.perf_counter()
            new = tuner.act(obs)
            loop.timing["tuner"] += time.perf_counter() - k0
            loop.apply(new, obs)
    finally:
        loop.close()
    run = loop.episode_run(ref_path, l_min, wall0, setup.difficulty)
    # A tuner with something to say about its episode (a chooser: the member it held;
    # a DQN over library members: the decisions each member held).
    record = getattr(tuner, "record", None)
    said = record() if callable(record) else None
    if said:
        run.result.extra["tuner"] = said
    return run


class WorldSetup:
    """What an episode needs of its world before the robot moves; it depends on the
    world, obstacle and seed fields of the spec (and the robot's radius) alone."""

    def __init__(self, spec: EpisodeSpec, world: World, ref_path: np.ndarray, l_min: float):
        self.world = world
        self.ref_path = ref_path  # (K, 2) true-map shortest path, read-only
        self.l_min = float(l_min)  # its length [m]
        self._spec = spec
        self._difficulty: dict | None = None

    @property
    def difficulty(self) -> dict:
        """The world's BARN difficulty metrics along the reference path, computed on
        first use (a DQN rollout never asks for them)."""
        if self._difficulty is None:
            self._difficulty = world_difficulty(self._spec, self.world, self.ref_path)
        return self._difficulty


_WORLDS: OrderedDict[str, WorldSetup] = OrderedDict()


def world_key(spec: EpisodeSpec) -> str:
    """The spec's fields that decide its world: equal keys, equal worlds."""
    return json.dumps(
        [dataclasses.asdict(spec.world), dataclasses.asdict(spec.obstacles), int(spec.seed),
         float(spec.robot.radius)],
        sort_keys=True, default=str,
    )  # fmt: skip


def episode_world(spec: EpisodeSpec) -> WorldSetup:
    """The episode's world, reference path and (when asked) difficulty, built once
    per process for each world key (the last WORLD_CACHE_SIZE kept). The world is the one
    `world_from_spec` builds, bit for bit; its arrays are made read-only, since
    every episode of that world shares them."""
    key = world_key(spec)
    hit = _WORLDS.get(key)
    if hit is not None:
        _WORLDS.move_to_end(key)
        return hit
    world = world_from_spec(spec)
    ref_path, l_min = episode_reference(spec, world)
    for a in (world.walls, world.holes, world.zones, world.true_walls, world.rho_regions,
              ref_path, getattr(world.density, "data", None), world.reference):  # fmt: skip
        if isinstance(a, np.ndarray):
            a.setflags(write=False)
    setup = WorldSetup(spec, world, ref_path, l_min)
    _WORLDS[key] = setup
    while len(_WORLDS) > WORLD_CACHE_SIZE:
        _WORLDS.popitem(last=False)
    return setup


def episode_reference(spec: EpisodeSpec, world) -> tuple[np.ndarray, float]:
    """The true-map shortest path of the episode and its length l_min [m]."""
    true_grid = world.occupancy(spec.world.resolution, obstacles=True)
    return reference_path(true_grid, world.start[:2], world.goal, spec.robot.radius)


def world_difficulty(spec: EpisodeSpec, world, ref_path: np.ndarray | None = None) -> dict:
    """The world's BARN difficulty metrics along its reference path (computed when
    not given). The settings are fixed, not the episode's parameters, so the
    numbers describe the world alone."""
    true_grid = world.occupancy(spec.world.resolution, obstacles=True)
    if ref_path is None:
        ref_path, _ = reference_path(true_grid, world.start[:2], world.goal, spec.robot.radius)
    return measure(true_grid, ref_path).as_dict()


class EpisodeLoop:
    """The episode loop as a stepper: it runs the sim until the next tuner
    decision is due, hands out the observation, and resumes after `apply`.

    `simulate` and the gymnasium environment both drive it, so an episode
    stepped from outside is the same episode, bit for bit. A decision falls
    at the start of a local cycle, before that cycle's scan: the observation
    holds the previous cycle's scan and the new parameters act on this cycle.
    """

    navigator_cls = Navigator

    def __init__(
        self, spec: EpisodeSpec, world, params, snapshot_times=(), record_samples=False,
        frame_every: int = 0,
    ):  # fmt: skip
        from navtuner_cli.sim.simulator import Simulator

        self.spec, self.world = spec, world
        dt = spec.robot.dt
        self.sub_steps = max(1, int(round((1.0 / spec.planner.local_rate) / dt)))
        self.cycles_per_tuner = max(
            1, int(round(spec.episode.tuner_period / (self.sub_steps * dt)))
        )
        self.max_cycles = int(math.ceil(spec.episode.timeout / (self.sub_steps * dt)))
        self.goal = np.asarray(world.goal, dtype=float)
        self.tol = spec.planner.goal_tolerance
        self.stuck_after = spec.episode.no_progress_timeout
        self.record_samples = record_samples

        self.sim = Simulator(world, spec.robot, spec.sensor)
        try:
            self.sim.reset()
            known_grid = world.occupancy(spec.world.resolution, obstacles=False)
            self.nav = self.navigator_cls(
                known_grid, world.goal, spec.planner, spec.robot, params, spec.sensor.range_max
            )
        except BaseException:
            self.sim.close()
            raise
        sim = self.sim
        self.trace = [{"t": 0.0, **params.as_dict()}]
        self.path = [[0.0, float(sim.pose[0]), float(sim.pose[1])]]
        self.snapshots: list[Snapshot] = []
        self.samples: list[dict] = []
        self.commands: list[tuple[float, float]] = []
        self._pending_snaps = sorted(snapshot_times)
        self._frame_every = int(frame_every)
        self.frames: list[Snapshot] = []
        self.timing = {"sensing": 0.0, "physics": 0.0, "tuner": 0.0}
        self.length = 0.0
        self._best_dist = np.inf
        self._last_progress_t = 0.0
        self.outcome = "timeout"
        self.done = False
        self._cycle = 0
        self._decided = -1  # the cycle whose decision has been handed out
        self._last_scan = None
        self._closed = False
        # The run's clock (episode.clock_start_distance, BARN's rule): it starts at the
        # sim time the robot is first that far from its start pose, interpolated within
        # the local cycle; None until then. Without the rule it starts at 0.
        self._clock_distance = float(spec.episode.clock_start_distance)
        self.clock_start: float | None = 0.0 if self._clock_distance <= 0.0 else None
        self._start_xy = (float(sim.pose[0]), float(sim.pose[1]))
        self._last_offset = 0.0  # distance from the start pose at the last cycle's end [m]

    def next_decision(self) -> Observation | None:
        """Run until a tuner decision is due; its observation, or None once the episode ended."""
        while not self.done:
            if self._cycle >= self.max_cycles:
                self.done = True
                break
            cycle = self._cycle
            if cycle > 0 and cycle % self.cycles_per_tuner == 0 and self._decided != cycle:
                self._decided = cycle
                return Observation(
                    t=self.sim.time,
                    pose=self.sim.pose.copy(),
                    egocircle=self.nav.egocircle.observation(),
                    scan=self._last_scan,
                    params=self.nav.params,
                )
            self._run_cycle()
        return None

    def apply(self, new: Params, obs: Observation) -> None:
        """Apply the tuner's parameters for the decision `obs` (from `next_decision`)."""
        nav = self.nav
        if self.record_samples:
            self.samples.append(
                {"t": obs.t, "egocircle": obs.egocircle, "scan": obs.scan, "params": nav.params, "pose": obs.pose}
            )  # fmt: skip
        if new != nav.params:
            nav.set_params(new)
        self.trace.append({"t": round(obs.t, 6), **new.as_dict()})

    def _run_cycle(self) -> None:
        sim, nav = self.sim, self.nav
        t = sim.time
        s0 = time.perf_counter()
        self._last_scan = sim.scan()
        self.timing["sensing"] += time.perf_counter() - s0
        step = nav.step(t, sim.pose, sim.velocity, self._last_scan, sim.scan_angles)
        if self._pending_snaps and t >= self._pending_snaps[0]:
            self._pending_snaps.pop(0)
            self.snapshots.append(_snapshot(t, sim.pose, step, nav))
        if self._frame_every > 0 and self._cycle % self._frame_every == 0:
            self.frames.append(_snapshot(t, sim.pose, step, nav))

        self.commands.append((step.v, step.w))
        p0 = time.perf_counter()
        ended, steps = sim.drive(step.v, step.w, self.sub_steps, self.goal, self.tol)
        length = self.length
        for d in steps:  # one addition per step, in order: the path length's rounding
            length += d
        self.length = length
        if ended:
            self.outcome = ended
        self.timing["physics"] += time.perf_counter() - p0
        pose = sim.pose
        self.path.append([round(sim.time, 6), float(pose[0]), float(pose[1])])
        if self.clock_start is None:
            self._start_clock(t, float(pose[0]), float(pose[1]))
        self._cycle += 1
        if ended:
            self.done = True
            return
        stuck_after = self.stuck_after
        if stuck_after > 0:
            # Progress = the navigation function (cost to the goal around known
            # obstacles) falling, so a detour the maze forces counts as progress.
            dist = float(nav.global_planner.cost_to_go(sim.pose[:2])[0])
            if not np.isfinite(dist):
                dist = self._best_dist
            if dist < self._best_dist - PROGRESS_STEP:
                self._best_dist, self._last_progress_t = dist, sim.time
        if stuck_after > 0 and sim.time - self._last_progress_t >= stuck_after:
            self.outcome = "stuck"
            self.done = True

    def _start_clock(self, t0: float, x: float, y: float) -> None:
        """Start the run's clock if the robot, at (x, y) at the end of the cycle that
        began at `t0`, is now `clock_start_distance` from its start; the timeout then
        counts from the clock's start."""
        d1 = math.hypot(x - self._start_xy[0], y - self._start_xy[1])
        d0, self._last_offset = self._last_offset, d1
        if d1 < self._clock_distance:
            return
        t1 = float(self.sim.time)
        frac = (self._clock_distance - d0) / (d1 - d0) if d1 > d0 else 1.0
        self.clock_start = t0 + min(max(frac, 0.0), 1.0) * (t1 - t0)
        period = self.sub_steps * self.spec.robot.dt
        self.max_cycles = int(math.ceil((self.clock_start + self.spec.episode.timeout) / period))

    @property
    def pose(self) -> np.ndarray:
        return self.sim.pose.copy()

    @property
    def time(self) -> float:
        return float(self.sim.time)

    def close(self) -> None:
        if not self._closed:
            self._final_pose = self.sim.pose.copy()
            self._final_time = float(self.sim.time)
            self.sim.close()
            self._closed = True

    def episode_run(self, ref_path, l_min: float, wall0: float, difficulty: dict) -> EpisodeRun:
        """The finished episode as an `EpisodeRun` (`wall0`: perf_counter at its start;
        `difficulty`: the world's metrics)."""
        self.close()
        spec, world, nav = self.spec, self.world, self.nav
        timings = dict(self.timing)
        timings.update({k: v for k, v in nav.timers.total.items()})
        outcome, length = self.outcome, self.length
        clock = self.clock_start
        # AT: time on the run's clock (the whole episode while the clock never started).
        run_time = self._final_time - (clock if clock is not None else 0.0)
        if self._clock_distance > 0.0 and outcome == "success" and run_time > spec.episode.timeout:
            # The limit falls inside the last cycle when the clock started mid-cycle: a
            # goal reached after it is a timeout, as in BARN. (Without the rule the last
            # cycle ends at the limit and outcomes stay as they always were.)
            outcome = "timeout"
        spl = 0.0
        if outcome == "success" and math.isfinite(l_min) and l_min > 0:
            spl = l_min / max(length, l_min)
        barn_score = barn_time = None
        if getattr(world, "reference", None) is not None:  # a benchmark world's own path
            barn_time = float(run_time)
            barn_score = barn.score(
                outcome == "success", barn.path_length(world.reference), run_time
            )
        timings["wall"] = time.perf_counter() - wall0
        result = EpisodeResult(
            outcome=outcome,
            path_length=float(length),
            time=float(self._final_time),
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
            difficulty=dict(difficulty),
            barn_score=barn_score,
            barn_time=barn_time,
            clock_start=None if clock is None else float(clock),
            param_trace=self.trace,
            path=self.path if spec.episode.record_trace else [],
            extra={"timing": timings, "replan_ms": [1e3 * d for d in nav.timers.replans]},
        )
        return EpisodeRun(
            result, world, ref_path, self.snapshots, self.samples,
            final_pose=self._final_pose, commands=self.commands, frames=self.frames,
        )  # fmt: skip


def _snapshot(t, pose, step, nav) -> Snapshot:
    c, s = math.cos(pose[2]), math.sin(pose[2])
    rot = np.array([[c, s], [-s, c]])  # robot frame -> world frame, applied on the right
    gaps = step.local.gaps
    goals = np.array([g.goal for g in gaps]).reshape(-1, 2)
    sides = np.array([[g.right_point, g.left_point] for g in gaps]).reshape(-1, 2, 2)
    ego = nav.egocircle.points(float(nav.params.max_depth))
    return Snapshot(
        t=float(t),
        pose=np.asarray(pose, dtype=float).copy(),
        candidates=[np.asarray(cand).copy() for cand in step.local.candidates],
        selected=int(step.local.selected),
        gap_points=goals @ rot + pose[:2],
        global_path=None if nav.path is None else nav.path.copy(),
        ego_points=np.asarray(ego, dtype=float).reshape(-1, 2) @ rot + pose[:2],
        gap_sides=sides @ rot + pose[:2],
        params=nav.params.as_dict(),
    )
