"""DQN training: the learner loop of `navtuner train dqn`.

Rollouts run in `tuner.dqn.actors` parallel actor processes (a loky process
pool of their own; in-process for one actor) while the learner trains in this process.
The learner consumes rollouts strictly in index order: it stores a rollout's
transitions and takes its gradient steps (one per `train_every` transitions
once `learning_starts` are stored), then hands the next rollout to the actors.
Up to `8 * actors` rollouts are in flight, so an actor that finishes early
takes queued work instead of waiting for the slowest rollout of a batch.

Which policy a rollout uses is fixed by its index, never by timing (see
`policy_index`): rollout i gets the snapshot taken after the learner has
consumed rollout i - depth (depth = rollouts in flight), the learner's
environment-step count at that moment (epsilon continues from there) and its
own seeds, both drawn from SeedSequence([seed, rollout index]). Checkpoints and
the end of the warm phase are barriers: no rollout after one uses a policy from
before it. So a training is reproducible for a fixed actor count, and a resumed
training runs the rollouts an uninterrupted one would.

Training episodes (REFERENCE sections 3, 6): the training maze (layout 0) with
the non-uniform obstacle density at 100 % of the obstacles, a
`tuner.dqn.episode_timeout` limit (600 s) and the `tuner.dqn.no_progress_timeout`
cut-off: a rollout whose navigation-function distance to the goal has not
fallen by 0.5 m for that long ends as `stuck`, a failure (-1000) of its own.
Overrides given by the user come after these and win.

Warm start (tuner.init=warm): the first `warm_rollouts` rollouts are driven by
the best-value curves at the robot's true local density (the oracle's choice);
their decisions label the states with the expert bins, the learner takes
large-margin imitation steps on those labels instead of TD steps, and the
transitions also fill the replay buffer. RL follows. Epsilon follows the rollout
index over the whole budget, so RL starts at the epsilon of rollout
`warm_rollouts` (0.62 for the dqn_2d_warm preset), not at 1.

Outputs, in runs/<name>/models/<tuner.name>/ (name defaults to train_<tuner.name>):
- model.pt: the greedy policy the dqn tuner loads (no replay buffer);
- train_state.pt: agent, optimiser, replay buffer, labels and counters, written
  (atomically) every `checkpoint_every` rollouts and at the end: a rerun of the
  same config resumes from it; another config under the same name is refused
  unless forced;
- train_log.csv: one row per rollout (rollout, steps, return, outcome, success,
  sr_window, epsilon, loss, lr); rows past the last checkpoint are dropped on
  resume, as those rollouts run again;
- train_curves.png: return, success rate over the window, epsilon and loss;
- snapshots/model_rNNNNNN.pt: the greedy policy every `eval_every` rollouts
  (and at 0 and at the end), evaluated by `greedy_eval` into eval_log.csv,
  eval_reference.csv and greedy_curve.png.

Exploration: rollout i explores with epsilon decaying from eps_start to
eps_end over the first `eps_fraction` of the `rollouts` budget (by rollout
index, so the same rollout always gets the same epsilon), then eps_end.

The config hash leaves out `rollouts`, `checkpoint_every` and `actors`, so a
finished training can be extended, or resumed with another actor count.
"""

from __future__ import annotations

import csv
import dataclasses
import math
import os
import time
from collections import Counter, deque
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from navtuner_cli import atomic
from navtuner_cli.errors import NavTunerError
from navtuner_cli.learn.training_world import (  # noqa: F401 - TRAIN_WORLD re-exported
    TRAIN_WORLD,
    rollout_world,
    train_world,
    training_episode,
)
from navtuner_cli.runfolder import MODEL_FILE, SNAPSHOT_DIR
from navtuner_cli.runfolder import TRAIN_CURVES_FILE as CURVES_FILE
from navtuner_cli.runfolder import TRAIN_LOG_COLUMNS as LOG_COLUMNS  # noqa: F401 - re-exported
from navtuner_cli.runfolder import TRAIN_LOG_FILE as LOG_FILE
from navtuner_cli.runfolder import TRAIN_STATE_FILE as STATE_FILE
from navtuner_cli.spec import EpisodeSpec, without_added_defaults
from navtuner_cli.vocab import LIBRARY_SPACE

SR_WINDOW = 50  # rollouts in the logged success rate
# Not part of the config hash: they change how long or how wide, not what is learnt.
_UNHASHED = (
    "rollouts",
    "checkpoint_every",
    "actors",
    "eval_every",
    "eval_episodes",
    "eval_seed_start",
)


@dataclass
class TrainSetup:
    """A composed, validated training: the base rollout spec and where it writes."""

    spec: EpisodeSpec  # rollout spec; its seed is the training seed
    name: str
    out_dir: Path
    config_hash: str
    expert_table: dict | None  # best values (warm start), else None
    overrides: tuple[str, ...] = ()  # the user's overrides, for the greedy evaluation
    study: str = ""  # the id of the study it trains for (paths.study), kept in its models
    library: dict | None = None  # space library: the library whose members are the actions

    @property
    def n_obs(self) -> int:
        if self.spec.tuner.observation == "egocircle":
            return int(self.spec.planner.egocircle_bins)
        return int(self.spec.sensor.rays)


@dataclass
class TrainSummary:
    out_dir: Path
    model_path: Path
    log_path: Path
    curves_path: Path | None
    rollouts: int  # total after this call
    resumed_from: int  # rollouts already done when this call started
    wall_time: float  # [s]
    sr_window: float
    epsilon: float
    outcomes: dict = field(default_factory=dict)  # of this call's rollouts
    mean_sim_time: float = float("nan")  # [s] per rollout of this call
    mean_steps: float = float("nan")


def prepare(overrides=(), name: str | None = None, note=None) -> TrainSetup:
    """Compose and validate a training config; nothing is written. `note` gets the
    line naming the best-values file a warm start reads and where it came from."""
    from navtuner_cli.config import check_sweep_name, compose, episode_spec, runs_dir
    from navtuner_cli.policy import checkpoint
    from navtuner_cli.tuners.registry import check_spec

    cfg = compose([*train_world(overrides), *overrides])
    spec = episode_spec(cfg)
    tuner = check_spec(spec.tuner)
    if tuner.kind != "dqn":
        raise NavTunerError(
            f"navtuner train dqn needs a dqn tuner (tuner=dqn_2d_scratch, dqn_2d_warm, dqn_7d), "
            f"got tuner={tuner.name} of kind {tuner.kind!r}"
        )
    d = tuner.dqn
    # The config table bounds each value alone; the held-out seeds must also end
    # below the training rollouts'.
    if not d.eval_seed_start < TRAIN_SEED_BASE - d.eval_episodes:
        raise NavTunerError(f"tuner.dqn.eval_seed_start={d.eval_seed_start} is out of range")
    spec = training_episode(spec, record_trace=False)
    if d.train_seed is not None:  # the preset's own training seed wins over `seed`
        spec = dataclasses.replace(spec, seed=int(d.train_seed))
    name = check_sweep_name(name or f"train_{tuner.name}")
    runs = runs_dir(cfg)
    table = library = None
    if tuner.space == LIBRARY_SPACE:
        library = _library(tuner)
        if note is not None:
            note(f"{tuner.name}: library {tuner.library} ({len(library['members'])} members)")
    if library is not None and tuner.init == "warm" and d.warm_rollouts > 0:
        table = {"member": 0}  # the expert holds member 0, the best single setting
    elif tuner.init == "warm" and d.warm_rollouts > 0:
        from navtuner_cli.tuners.lookup import find_best_values
        from navtuner_cli.tuners.oracle import read_best_values

        found = find_best_values(tuner, runs, shipped=bool(cfg.paths.shipped))
        table = read_best_values(found.path)
        if note is not None:
            note(found.line(tuner.name))
    hashed = without_added_defaults(spec.to_dict())  # an older training still resumes
    hashed["tuner"]["model"] = ""
    for key in _UNHASHED:
        hashed["tuner"]["dqn"].pop(key)
    hashed_parts = {"spec": hashed, "expert": table}
    if library is not None:  # the members, not the file's path, are what is learnt
        hashed_parts["library"] = library
        hashed["tuner"].pop("library", None)
    config_hash = checkpoint.config_hash(hashed_parts)
    return TrainSetup(
        spec,
        name,
        runs / name / "models" / tuner.name,
        config_hash,
        table,
        tuple(overrides),
        study=str(cfg.paths.study),
        library=library,
    )


def _library(tuner) -> dict:
    """The library a space-library tuner's actions are the members of."""
    from navtuner_cli.policy import library as lib

    if not tuner.library:
        raise NavTunerError(
            f"tuner {tuner.name} has space library but no tuner.library: give the "
            f"library.json its actions are the members of (navtuner library build)"
        )
    return lib.read(tuner.library)


# Training rollouts draw their episode seeds from [2^30, 2^31); collection,
# searches, greedy evaluation and final evaluation use seeds below 2^30, so no
# evaluated problem was ever a training problem.
TRAIN_SEED_BASE = 2**30


def rollout_seeds(train_seed: int, index: int) -> tuple[int, int]:
    """(episode seed, exploration seed) of rollout `index` (0-based)."""
    a, b = np.random.SeedSequence([int(train_seed), int(index)]).generate_state(2)
    return TRAIN_SEED_BASE + int(a) % TRAIN_SEED_BASE, int(b)


class LabelSet:
    """Ring buffer of (model input, expert bins) pairs for the warm start."""

    def __init__(self, capacity: int, n_in: int, n_branches: int):
        self.x = np.zeros((capacity, n_in), np.float32)
        self.idx = np.zeros((capacity, n_branches), np.int64)
        self.capacity, self.size, self.pos = int(capacity), 0, 0

    def extend(self, x: np.ndarray, idx: np.ndarray) -> None:
        for j in range(len(x)):
            self.x[self.pos], self.idx[self.pos] = x[j], idx[j]
            self.pos = (self.pos + 1) % self.capacity
            self.size = min(self.size + 1, self.capacity)

    def sample(self, rng: np.random.Generator, n: int) -> tuple[np.ndarray, np.ndarray]:
        j = rng.integers(0, self.size, size=int(n))
        return self.x[j], self.idx[j]

    def state_dict(self) -> dict:
        return {
            "x": self.x[: self.size].copy(),
            "idx": self.idx[: self.size].copy(),
            "pos": self.pos,
        }

    def load_state_dict(self, state: dict) -> None:
        n = len(np.asarray(state["idx"]))
        self.x[:n], self.idx[:n] = np.asarray(state["x"]), np.asarray(state["idx"])
        self.size, self.pos = n, int(state["pos"])


class Trainer:
    """The learner: agent, replay buffer, expert labels, log and checkpoints."""

    def __init__(self, setup: TrainSetup, force: bool = False):
        from navtuner_cli.learn.dqn import DQNAgent
        from navtuner_cli.policy import actions

        self.setup = setup
        spec = setup.spec
        self.cfg = spec.tuner.dqn
        codec = actions.for_space(spec.tuner.space, setup.library)
        self.names = codec.names
        self.out = setup.out_dir
        self.state_path, self.model_path = self.out / STATE_FILE, self.out / MODEL_FILE
        self.log_path = self.out / LOG_FILE
        self.agent = DQNAgent(
            spec.tuner.arch,
            setup.n_obs,
            codec,
            self.cfg,
            hidden=spec.tuner.hidden,
            circular=spec.tuner.observation == "egocircle",
            seed=spec.seed,
            budget=self.cfg.rollouts,
            budget_unit="rollouts",
        )
        self.labels = LabelSet(self.cfg.buffer_size, self.agent.n_in, len(self.names))
        self.rows: list[dict] = []
        if force:
            for f in (self.state_path, self.model_path, self.log_path, self.out / CURVES_FILE):
                f.unlink(missing_ok=True)
        if self.state_path.is_file():
            self._resume()
        self._write_log(self.rows)
        self.recent = deque((int(r["success"]) for r in self.rows[-SR_WINDOW:]), maxlen=SR_WINDOW)

    # ------------------------------------------------------------ state

    def _resume(self) -> None:
        from navtuner_cli.policy import checkpoint

        state, meta = checkpoint.load(self.state_path, {"kind": "dqn"})
        if meta.get("config_hash") != self.setup.config_hash:
            raise NavTunerError(
                f"{self.out} holds a training with another config (hash {meta.get('config_hash')}, "
                f"this one {self.setup.config_hash}); use --force to restart it or another --name"
            )
        try:
            self.agent.load_state_dict(state["agent"])
            self.labels.load_state_dict(state["labels"])
        except (KeyError, RuntimeError, ValueError) as exc:
            first = str(exc).strip().splitlines()[0] if str(exc).strip() else type(exc).__name__
            raise NavTunerError(f"cannot resume from {self.state_path}: {first}") from None
        self.rows = _read_log(self.log_path)[: self.agent.rollouts]
        if len(self.rows) != self.agent.rollouts:
            raise NavTunerError(
                f"{self.log_path} holds {len(self.rows)} rollouts, the checkpoint "
                f"{self.agent.rollouts}; use --force to restart"
            )

    def checkpoint(self) -> None:
        from navtuner_cli.policy import checkpoint

        spec = self.setup.spec
        meta = self._meta()
        space, obs = spec.tuner.space, spec.tuner.observation
        # The log first: a kill between the two files leaves rows the state
        # will drop on resume, never a state without its rows.
        self._flush_log()
        state = {
            "agent": self.agent.state_dict(include_buffer=True),
            "labels": self.labels.state_dict(),
        }
        checkpoint.save(self.state_path, state, self.agent.metadata(space, obs, **meta))
        self.agent.save(self.model_path, space, obs, include_buffer=False, **meta)

    def _meta(self) -> dict:
        """What every file of this training records besides the agent's metadata."""
        meta = {
            "config_hash": self.setup.config_hash,
            "train_name": self.setup.name,
            "seed": int(self.setup.spec.seed),
        }
        if self.setup.study:
            meta["study"] = self.setup.study
        return meta

    def snapshot_due(self) -> bool:
        """A greedy-evaluation snapshot is due after every `eval_every` rollouts
        (and of the untrained policy, at 0) and at the end of the budget."""
        k, r = int(self.cfg.eval_every), self.agent.rollouts
        if k <= 0 or (r % k and r != int(self.cfg.rollouts)):
            return False
        return not snapshot_path(self.out, r).is_file()

    def snapshot(self) -> Path:
        """The current greedy policy, as a model file the dqn tuner loads."""
        spec = self.setup.spec
        meta = self._meta()
        path = snapshot_path(self.out, self.agent.rollouts)
        self.agent.save(
            path, spec.tuner.space, spec.tuner.observation, include_buffer=False, **meta
        )
        return path

    def _write_log(self, rows: list[dict]) -> None:
        self.out.mkdir(parents=True, exist_ok=True)
        with atomic.atomic_write(self.log_path, newline="", perms=0o644) as fh:
            w = csv.DictWriter(fh, fieldnames=LOG_COLUMNS)
            w.writeheader()
            w.writerows(rows)
        self._log = open(self.log_path, "a", newline="")  # noqa: SIM115 - kept open for appends
        self._writer = csv.DictWriter(self._log, fieldnames=LOG_COLUMNS)

    def _flush_log(self) -> None:
        self._log.flush()
        os.fsync(self._log.fileno())

    def close(self) -> None:
        self._log.close()

    # ------------------------------------------------------------ learning

    def learn(self, out: dict, warm: bool) -> list[float]:
        """Store one rollout's transitions and take the gradient steps due; their losses."""
        agent, cfg, t = self.agent, self.cfg, out["transitions"]
        losses = []
        n = len(t["rewards"])
        if warm:
            self.labels.extend(t["obs"], out["labels"])
            for j in range(n):
                agent.store(
                    t["obs"][j], t["actions"][j], t["rewards"][j], t["next_obs"][j], t["dones"][j]
                )
                if agent.env_steps % cfg.train_every == 0:
                    x, idx = self.labels.sample(agent.buffer.rng, cfg.batch_size)
                    losses.append(agent.imitation_update(x, idx)["losses/imitation"])
            return losses
        for j in range(n):
            m = agent.observe(
                t["obs"][j], t["actions"][j], t["rewards"][j], t["next_obs"][j], t["dones"][j]
            )
            if m is not None:
                losses.append(m["losses/td_loss"])
        return losses

    def record(self, summary: dict, losses: list[float]) -> dict:
        self.recent.append(int(summary["success"]))
        row = {
            "rollout": self.agent.rollouts,
            "steps": summary["steps"],
            "return": f"{summary['return']:.3f}",
            "outcome": summary["outcome"],
            "success": summary["success"],
            "sr_window": f"{sum(self.recent) / len(self.recent):.3f}",
            "epsilon": f"{summary['epsilon']:.5f}",
            "loss": f"{float(np.mean(losses)):.6g}" if losses else "",
            "lr": f"{self.agent.optimizer.param_groups[0]['lr']:g}",
        }
        self.rows.append(row)
        self._writer.writerow(row)
        self._log.flush()  # readable while training runs
        return row


def snapshot_path(out_dir: Path, rollouts: int) -> Path:
    return Path(out_dir) / SNAPSHOT_DIR / f"model_r{int(rollouts):06d}.pt"


def snapshots(out_dir: Path) -> list[tuple[int, Path]]:
    """(rollouts, path) of every greedy snapshot of a training, in order."""
    found = []
    for p in sorted((Path(out_dir) / SNAPSHOT_DIR).glob("model_r*.pt")):
        try:
            found.append((int(p.stem.removeprefix("model_r")), p))
        except ValueError:
            continue
    return found


def policy_index(i: int, depth: int, checkpoint_every: int, warm_n: int, start: int = 0) -> int:
    """How many rollouts the learner has consumed when rollout `i` is handed out,
    i.e. which snapshot it acts with: depth - 1 rollouts before its own
    (`depth` rollouts in flight), but never one from before the last barrier
    (a checkpoint, the end of the warm phase, or `start`, where this call began)."""
    barrier = max((i // checkpoint_every) * checkpoint_every, int(start))
    if 0 < warm_n <= i:
        barrier = max(barrier, warm_n)
    return max(barrier, i - depth + 1)


# Rollouts in flight per actor. Rollout lengths vary ~10x (a 60 s cut-off
# against a 600 s timeout) and the learner consumes them in order, so while one
# actor drives a long rollout the others need queued work. With 2 actors, 8 per
# actor gave 1.2-1.3x the rollouts per hour of 2 per actor (bench_dqn, same
# session); the policy a rollout acts with is then 15 rollouts old.
IN_FLIGHT_PER_ACTOR = 8


def in_flight(actors: int) -> int:
    """Rollouts in flight with `actors` actor processes."""
    return 1 if actors <= 1 else IN_FLIGHT_PER_ACTOR * int(actors)


def train(
    setup: TrainSetup,
    force: bool = False,
    on_rollout: Callable[[dict, dict], None] | None = None,
    plot: bool = True,
) -> TrainSummary:
    """Train (or resume) `setup`; `on_rollout(row, summary)` after each rollout."""
    import torch

    from navtuner_cli.learn.rollout import rollout

    t0 = time.perf_counter()
    trainer = Trainer(setup, force)
    agent, cfg, spec = trainer.agent, trainer.cfg, setup.spec
    start = agent.rollouts
    total = int(cfg.rollouts)
    warm_n = int(cfg.warm_rollouts) if setup.expert_table is not None else 0
    base = spec.to_dict()
    sims, steps, outcomes = [], [], Counter()
    pool = None
    torch.set_num_threads(1)
    depth = in_flight(int(cfg.actors)) if total - start > 1 else 1
    every = int(cfg.checkpoint_every)
    pending: dict[int, object] = {}  # rollout index -> future (or result, in-process)
    try:
        if depth > 1:
            # A private pool: loky's reusable executor is the one joblib.Parallel
            # shares, and a sweep run later in this process must not inherit it.
            from joblib.externals.loky import ProcessPoolExecutor

            from navtuner_cli.experiment.executors import THREAD_VARS, ignore_interrupts
            from navtuner_cli.experiment.kernels import compile_kernels

            # here, once, rather than in every actor at the same time
            compile_kernels(spec, workers=int(cfg.actors))
            pool = ProcessPoolExecutor(
                max_workers=int(cfg.actors),
                env=dict.fromkeys(THREAD_VARS, "1"),
                initializer=ignore_interrupts,  # Ctrl-C is the learner's to handle
            )
        if trainer.snapshot_due():
            trainer.snapshot()
        nxt = start
        while agent.rollouts < total:
            consumed = agent.rollouts
            # Hand out every rollout whose snapshot is the current one.
            policy = None
            while nxt < total and policy_index(nxt, depth, every, warm_n, start) == consumed:
                if policy is None:
                    policy = agent.policy_state()
                ep_seed, ex_seed = rollout_seeds(spec.seed, nxt)
                warm = nxt < warm_n
                episode = rollout_world({**base, "seed": ep_seed}, nxt, cfg.world_indices)
                job = (episode, policy, agent.epsilon(nxt), ex_seed,
                       setup.expert_table if warm else None, warm)  # fmt: skip
                pending[nxt] = pool.submit(rollout, *job) if pool is not None else rollout(*job)
                nxt += 1
            i = consumed
            out = pending.pop(i)
            if pool is not None:
                out = out.result()
            losses = trainer.learn(out, i < warm_n)
            agent.rollouts = i + 1
            s = out["summary"]
            row = trainer.record(s, losses)
            sims.append(s["time"])
            steps.append(s["steps"])
            outcomes[s["outcome"]] += 1
            if agent.rollouts % every == 0 or agent.rollouts == total:
                trainer.checkpoint()
            if trainer.snapshot_due():
                trainer.snapshot()
            if on_rollout is not None:
                on_rollout(row, s)
        if start >= total and not trainer.model_path.is_file():
            trainer.checkpoint()
        if trainer.snapshot_due():
            trainer.snapshot()
    except BaseException:
        if pool is not None:
            # Rollouts still running belong to an abandoned training: stop them.
            for f in pending.values():
                f.cancel()
            pool.shutdown(wait=False, kill_workers=True)
            pool = None
        raise
    finally:
        if pool is not None:
            pool.shutdown(wait=True)
        trainer.close()
    curves = None
    if plot and trainer.rows:
        from analysis.training_curves import plot_training_curves

        curves = plot_training_curves(
            trainer.rows, setup.out_dir / CURVES_FILE, setup.spec.tuner.name, window=SR_WINDOW
        )
    last = trainer.rows[-1] if trainer.rows else {}
    return TrainSummary(
        out_dir=setup.out_dir,
        model_path=trainer.model_path,
        log_path=trainer.log_path,
        curves_path=curves,
        rollouts=agent.rollouts,
        resumed_from=start,
        wall_time=time.perf_counter() - t0,
        sr_window=float(last.get("sr_window", "nan")),
        epsilon=agent.epsilon(),
        outcomes=dict(outcomes),
        mean_sim_time=float(np.mean(sims)) if sims else math.nan,
        mean_steps=float(np.mean(steps)) if steps else math.nan,
    )


def _read_log(path: Path) -> list[dict]:
    if not path.is_file():
        return []
    with open(path, newline="") as fh:
        rows = list(csv.DictReader(fh))
    if rows and set(rows[0]) != set(LOG_COLUMNS):
        raise NavTunerError(f"{path} is not a training log (columns {sorted(rows[0])})")
    return rows


def train_with_progress(
    setup: TrainSetup, *, force: bool = False, quiet: bool = False
) -> TrainSummary:
    """`train` with a progress bar on stderr (rollouts done, SR over the window, epsilon)."""
    from navtuner_cli.progress import progress_bar

    progress, task = progress_bar(
        setup.spec.tuner.name, setup.spec.tuner.dqn.rollouts, quiet, {"sr": "SR", "eps": "eps"}
    )

    def on_rollout(row: dict, summary: dict) -> None:
        if progress is not None:
            progress.update(
                task, completed=int(row["rollout"]), sr=row["sr_window"], eps=row["epsilon"]
            )

    try:
        return train(setup, force=force, on_rollout=on_rollout)
    finally:
        if progress is not None:
            progress.stop()
