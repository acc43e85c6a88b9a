"""DQN training throughput and the effect of the no-progress cut-off.

    python benchmarks/bench_dqn.py train [--rollouts 40] [--actors 2] [--tuner dqn_7d]
        Trains `--rollouts` rollouts of `--tuner` (training worlds, 600 s limit,
        the preset's no-progress cut-off) in a temporary runs folder and reports
        rollouts per hour: overall, and steady (after the first rollout, i.e.
        without the actors' start-up), and the projected time of the preset's
        full training (start-up once + full rollouts at the steady rate).

    python benchmarks/bench_dqn.py cutoff [--rollouts 20] [--actors 2] [--cutoff 60]
        Runs the same untrained (epsilon = 1) 7D rollouts with the cut-off and
        without it (no_progress_timeout=0), and reports the wall time of each set
        and the outcomes, i.e. the training time the cut-off saves while
        exploration is random.

Both print one JSON object at the end. Timing on a shared machine is noisy:
compare numbers from the same run.
"""

from __future__ import annotations

import argparse
import json
import tempfile
import time
from collections import Counter


def bench_train(rollouts: int, actors: int, tuner: str, extra: list[str]) -> dict:
    from navtuner_cli.config import load_spec
    from navtuner_cli.pipelines.dqn_training import prepare, train

    with tempfile.TemporaryDirectory() as tmp:
        overrides = [
            f"tuner={tuner}",
            f"tuner.dqn.rollouts={rollouts}",
            f"tuner.dqn.actors={actors}",
            f"tuner.dqn.checkpoint_every={max(rollouts, 1)}",
            f"paths.runs_dir={tmp}",
            *extra,
        ]
        setup = prepare(overrides, name="bench")
        done: list[float] = []  # perf_counter when each rollout had been learnt from
        t0 = time.perf_counter()
        summary = train(setup, on_rollout=lambda row, s: done.append(time.perf_counter()))
        wall = time.perf_counter() - t0
    full = load_spec([f"tuner={tuner}"]).tuner.dqn.rollouts
    per_hour = rollouts / wall * 3600.0
    # Steady state: from the first learnt rollout to the last, so the actor
    # processes' start-up (imports, JIT cache loads: paid once per training) is
    # left out; the projection adds it back once.
    startup = done[0] - t0 if done else 0.0
    steady = (len(done) - 1) / (done[-1] - done[0]) * 3600.0 if len(done) > 1 else per_hour
    projected = (startup + full / steady * 3600.0) / 3600.0
    return {
        "mode": "train",
        "tuner": tuner,
        "actors": actors,
        "rollouts": rollouts,
        "wall_s": round(wall, 1),
        "rollouts_per_hour": round(per_hour),
        "steady_rollouts_per_hour": round(steady),
        "first_rollout_s": round(startup, 1),
        "full_rollouts": full,
        "projected_full_h": round(projected, 2),
        "outcomes": summary.outcomes,
        "mean_sim_s": round(summary.mean_sim_time, 1),
        "mean_steps": round(summary.mean_steps, 1),
    }


def bench_cutoff(rollouts: int, actors: int, cutoff: float, seed0: int) -> dict:
    from joblib import Parallel, delayed

    from navtuner_cli import params as P
    from navtuner_cli.config import load_spec
    from navtuner_cli.learn.dqn import DQNAgent
    from navtuner_cli.learn.rollout import rollout
    from navtuner_cli.pipelines.dqn_training import TRAIN_WORLD

    out = {"mode": "cutoff", "rollouts": rollouts, "actors": actors, "cutoff_s": cutoff}
    policy = None
    for label, npt in (("with_cutoff", cutoff), ("without_cutoff", 0.0)):
        specs = []
        for i in range(rollouts):
            spec = load_spec(
                [
                    "tuner=dqn_7d",
                    *TRAIN_WORLD,
                    "episode.timeout=600",
                    f"episode.no_progress_timeout={npt}",
                    f"seed={seed0 + i}",
                ]
            )
            specs.append(spec)
        if policy is None:
            cfg = specs[0].tuner.dqn
            policy = DQNAgent("mlp", 512, P.space("7d"), cfg, hidden=specs[0].tuner.hidden)
            policy = policy.policy_state()
        t0 = time.perf_counter()
        res = Parallel(n_jobs=actors, backend="loky")(
            delayed(rollout)(s.to_dict(), policy, 0, 1000 + i) for i, s in enumerate(specs)
        )
        wall = time.perf_counter() - t0
        sims = [r["summary"]["time"] for r in res]
        out[label] = {
            "wall_s": round(wall, 1),
            "sim_s_total": round(sum(sims), 1),
            "sim_s_max": round(max(sims), 1),
            "outcomes": dict(Counter(r["summary"]["outcome"] for r in res)),
        }
    w, wo = out["with_cutoff"]["wall_s"], out["without_cutoff"]["wall_s"]
    out["wall_saved_fraction"] = round(1.0 - w / wo, 3) if wo > 0 else None
    return out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawTextHelpFormatter)
    ap.add_argument("mode", choices=["train", "cutoff"])
    ap.add_argument("--rollouts", type=int, default=None)
    ap.add_argument("--actors", type=int, default=2)
    ap.add_argument("--tuner", default="dqn_7d")
    ap.add_argument("--cutoff", type=float, default=60.0)
    ap.add_argument("--seed0", type=int, default=0)
    ap.add_argument("overrides", nargs="*", help="extra Hydra overrides (train mode)")
    a = ap.parse_intermixed_args()
    if a.mode == "train":
        out = bench_train(a.rollouts or 40, a.actors, a.tuner, a.overrides)
    else:
        out = bench_cutoff(a.rollouts or 20, a.actors, a.cutoff, a.seed0)
    print(json.dumps(out))


if __name__ == "__main__":
    main()
