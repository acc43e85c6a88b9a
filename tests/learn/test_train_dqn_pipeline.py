"""Parallel actors with in-flight rollouts: which snapshot each rollout acts with
is fixed by its index, so trainings with 2 actors are reproducible and resume exactly."""

import pytest
import torch

from navtuner_cli.learn.dqn import EpsilonSchedule
from navtuner_cli.pipelines.dqn_training import in_flight, policy_index, prepare, train

TINY2 = [
    "tuner=dqn_2d_scratch",
    "tuner.dqn.actors=2",
    "tuner.dqn.episode_timeout=6",
    "tuner.dqn.learning_starts=2",
    "tuner.dqn.batch_size=4",
    "tuner.dqn.eps_fraction=0.5",
    "tuner.dqn.eval_every=0",
    "tuner.dqn.target_sync=3",
    "tuner.hidden=[16]",
]


def test_policy_index_lags_by_the_depth_and_stops_at_barriers():
    # One actor: every rollout acts with the policy after all earlier ones.
    assert [policy_index(i, 1, 50, 0) for i in range(5)] == [0, 1, 2, 3, 4]
    # Four in flight: rollout i waits only for rollout i - 4.
    assert [policy_index(i, 4, 50, 0) for i in range(8)] == [0, 0, 0, 0, 1, 2, 3, 4]
    # A checkpoint at 50: rollouts 50..53 all act with the policy after 50.
    assert [policy_index(i, 4, 50, 0) for i in (49, 50, 51, 53, 54)] == [46, 50, 50, 50, 51]
    # The warm phase ends at 7: RL rollouts never act with a warm-phase snapshot before it.
    assert [policy_index(i, 4, 50, 7) for i in (6, 7, 8, 11)] == [3, 7, 7, 8]
    # A call that starts at 5 (an extended training) cannot use older snapshots.
    assert [policy_index(i, 4, 50, 0, start=5) for i in (5, 8, 9)] == [5, 5, 6]
    assert in_flight(1) == 1 and in_flight(2) == 16


def _train(runs, extra, name="t", stop_at=None):
    seen = []
    setup = prepare([*TINY2, *extra, f"paths.runs_dir={runs}"], name=name)

    def on_rollout(row, s):
        seen.append(s)
        if stop_at is not None and int(row["rollout"]) == stop_at:
            raise KeyboardInterrupt  # killed after the checkpoint before this rollout

    summary = train(setup, on_rollout=on_rollout, plot=False)
    return setup, summary, seen


def _weights(path):
    return torch.load(path, weights_only=True)["state"]["online"]


@pytest.fixture(scope="module")
def straight(tmp_path_factory):
    return _train(
        tmp_path_factory.mktemp("a"), ["tuner.dqn.rollouts=6", "tuner.dqn.checkpoint_every=3"]
    )


def test_each_rollout_explores_at_its_index_in_the_budget(straight):
    setup, summary, seen = straight
    cfg = setup.spec.tuner.dqn
    # 6 rollouts, epsilon over half of them: 1 -> eps_end by rollout 3, whatever
    # the actors' timing or the rollouts' lengths.
    sched = EpsilonSchedule(cfg.eps_start, cfg.eps_end, 3, cfg.eps_schedule)
    assert len(seen) == 6 and all(s["steps"] > 0 for s in seen)
    assert [s["epsilon"] for s in seen] == pytest.approx([sched.value(i) for i in range(6)])
    assert seen[0]["epsilon"] == 1.0 and seen[3]["epsilon"] == pytest.approx(cfg.eps_end)


def test_two_actor_training_is_reproducible_and_resumes_exactly(straight, tmp_path):
    _, first, _ = straight
    # The same training again, in fresh processes: completion order may differ, the result not.
    _, again, _ = _train(tmp_path / "b", ["tuner.dqn.rollouts=6", "tuner.dqn.checkpoint_every=3"])
    # Killed during rollout 4 (checkpoint at 3), then run again: resumes at 3.
    # (Epsilon follows the budget, so resuming means the same `rollouts`.)
    with pytest.raises(KeyboardInterrupt):
        _train(tmp_path / "c", ["tuner.dqn.rollouts=6", "tuner.dqn.checkpoint_every=3"], stop_at=4)
    _, resumed, _ = _train(tmp_path / "c", ["tuner.dqn.rollouts=6", "tuner.dqn.checkpoint_every=3"])
    assert resumed.resumed_from == 3
    ref = _weights(first.model_path)
    for other in (again, resumed):
        w = _weights(other.model_path)
        assert ref.keys() == w.keys()
        for k in ref:
            assert torch.equal(ref[k], w[k]), k


def test_a_sweep_after_training_gets_a_working_joblib_pool(straight):
    # Training's actor pool is its own: joblib's shared loky executor still works.
    from joblib import Parallel, delayed

    assert Parallel(n_jobs=2, backend="loky")(delayed(abs)(-i) for i in range(4)) == [0, 1, 2, 3]


def test_a_training_in_barn_cycles_through_its_worlds(tmp_path, monkeypatch):
    from navtuner_cli.learn import rollout as actor
    from navtuner_cli.learn import training_world as W
    from navtuner_cli.pipelines.greedy_evaluation import _episode_overrides

    assert W.train_world(["tuner=dqn_7d"]) == W.TRAIN_WORLD
    assert W.train_world(["world=barn"]) == ()
    base = {"seed": 1, "world": {"name": "barn", "index": 0}}
    assert [W.rollout_world(base, i, [4, 9, 11])["world"]["index"] for i in range(5)] == [
        4,
        9,
        11,
        4,
        9,
    ]
    assert W.rollout_world(base, 3, []) is base and base["world"]["index"] == 0
    assert W.eval_worlds(range(1, 11), 5) == [1, 3, 5, 7, 9]
    assert W.eval_worlds([2, 3], 5) == [2, 3]

    ovs = ["world=barn", "tuner.dqn.world_indices=[1,2,3]", "tuner.dqn.eval_episodes=2"]
    setup = prepare([*TINY2, *ovs, "tuner.dqn.actors=1", "tuner.dqn.rollouts=3",
                     f"paths.runs_dir={tmp_path}"], name="barn")  # fmt: skip
    assert setup.spec.world.name == "barn"
    assert "sweep.axes={world.index:[1,2]}" in _episode_overrides(setup)
    worlds = []
    real = actor.rollout

    def spy(spec, *args):
        worlds.append(spec["world"]["index"])
        return real(spec, *args)

    monkeypatch.setattr(actor, "rollout", spy)  # one actor: rollouts run in this process
    train(setup, plot=False)
    assert worlds == [1, 2, 3]
