"""A tiny DQN training run: epsilon decays, every head learns, checkpoints restore, configs are guarded."""

import csv
import json

import numpy as np
import pytest
import torch

from navtuner_cli import params as P
from navtuner_cli.errors import NavTunerError
from navtuner_cli.learn.dqn import DQNAgent
from navtuner_cli.pipelines.dqn_training import prepare, rollout_seeds, train
from navtuner_cli.policy import checkpoint

# Rollouts of 6 s sim (decisions at 2 s and 4 s), one actor, a tiny network.
TINY = [
    "tuner=dqn_2d_scratch",
    "tuner.dqn.rollouts=4",
    "tuner.dqn.actors=1",
    "tuner.dqn.episode_timeout=6",
    "tuner.dqn.learning_starts=2",
    "tuner.dqn.train_every=1",
    "tuner.dqn.batch_size=4",
    "tuner.dqn.eps_fraction=0.5",
    "tuner.dqn.eval_every=2",
    "tuner.dqn.eval_episodes=2",
    "tuner.dqn.checkpoint_every=2",
    "tuner.dqn.target_sync=3",
    "tuner.hidden=[16]",
]


def _rows(path):
    with open(path, newline="") as fh:
        return list(csv.DictReader(fh))


@pytest.fixture(scope="module")
def trained(tmp_path_factory):
    runs = tmp_path_factory.mktemp("runs")
    setup = prepare([*TINY, f"paths.runs_dir={runs}"])
    summary = train(setup, plot=True)
    return setup, summary


def test_log_rows_epsilon_decays_and_lr_is_the_configured_one(trained):
    setup, summary = trained
    rows = _rows(summary.log_path)
    assert [int(r["rollout"]) for r in rows] == [1, 2, 3, 4]
    assert list(rows[0]) == ["rollout", "steps", "return", "outcome", "success", "sr_window", "epsilon", "loss", "lr"]
    eps = [float(r["epsilon"]) for r in rows]
    # Linear 1 -> 0.05 over half of the 4-rollout budget, by rollout index.
    np.testing.assert_allclose(eps, [1.0, 0.525, 0.05, 0.05], atol=1e-5)
    assert all(float(r["lr"]) == setup.spec.tuner.dqn.lr for r in rows)
    assert any(r["loss"] for r in rows)
    assert all(r["outcome"] in ("success", "collision", "timeout", "stuck") for r in rows)
    assert summary.curves_path is not None and summary.curves_path.stat().st_size > 0
    assert summary.model_path == setup.out_dir / "model.pt"
    assert setup.out_dir == setup.out_dir.parents[2] / "train_dqn_2d_scratch" / "models" / "dqn_2d_scratch"


def test_every_head_changes_and_checkpoints_restore(trained):
    setup, summary = trained
    cfg = setup.spec.tuner.dqn
    fresh = DQNAgent("mlp", 512, P.SPACE_2D, cfg, hidden=[16], seed=setup.spec.seed)
    state, meta = checkpoint.load(summary.model_path, {"kind": "dqn", "space": "2d"})
    online = state["online"]
    init = fresh.online.state_dict()
    heads = [k for k in init if k.startswith(("advantages.", "value."))]
    assert {k.split(".")[1] for k in heads if k.startswith("advantages.")} == {"0", "1"}
    for key in heads + ["trunk.body.0.weight"]:
        assert not torch.equal(online[key], init[key]), f"{key} did not train"
    assert meta["rollouts"] == 4 and meta["config_hash"] == setup.config_hash
    assert meta["epsilon"] == pytest.approx(float(_rows(summary.log_path)[-1]["epsilon"]))
    # The resumable state restores the same weights and counters.
    resumed = DQNAgent("mlp", 512, P.SPACE_2D, cfg, hidden=[16], seed=123)
    full, _ = checkpoint.load(setup.out_dir / "train_state.pt", {"kind": "dqn"})
    resumed.load_state_dict(full["agent"])
    for key, value in resumed.online.state_dict().items():
        assert torch.equal(value, online[key])
    assert resumed.rollouts == 4 and len(resumed.buffer) == resumed.env_steps > 0


def test_dqn_tuner_loads_the_trained_model(trained):
    from navtuner_cli.spec import TunerSpec
    from navtuner_cli.tuners.learned import DQNTuner

    _, summary = trained
    tuner = DQNTuner(TunerSpec(name="dqn_2d_scratch", kind="dqn", space="2d", model=str(summary.model_path)))
    assert tuner.n_obs == 512


def test_rerun_of_a_finished_training_adds_nothing_and_extension_resumes(trained):
    setup, summary = trained
    again = train(setup)
    assert again.resumed_from == 4 and again.rollouts == 4 and again.outcomes == {}
    runs = setup.out_dir.parents[2]
    more = prepare([*TINY, "tuner.dqn.rollouts=5", f"paths.runs_dir={runs}"])
    assert more.config_hash == setup.config_hash  # the rollout count is not part of it
    out = train(more, plot=False)
    assert out.resumed_from == 4 and out.rollouts == 5
    assert [int(r["rollout"]) for r in _rows(out.log_path)] == [1, 2, 3, 4, 5]


def test_another_config_under_the_same_name_is_refused(trained, tmp_path):
    setup, _ = trained
    runs = setup.out_dir.parents[2]
    other = prepare([*TINY, "tuner.dqn.lr=0.01", f"paths.runs_dir={runs}"])
    with pytest.raises(NavTunerError, match="another config.*--force"):
        train(other)


def test_greedy_snapshots_and_their_evaluation(trained):
    from navtuner_cli.pipelines import greedy_evaluation
    from navtuner_cli.pipelines.dqn_training import snapshots

    setup, summary = trained
    snaps = snapshots(setup.out_dir)
    done = checkpoint.load(summary.model_path)[1]["rollouts"]  # 4, or 5 once extended
    assert [r for r, _ in snaps] == sorted({0, 2, 4, done})
    # The last snapshot is the final policy; the first the untrained one.
    final = torch.load(summary.model_path, weights_only=True)["state"]["online"]
    last = torch.load(snaps[-1][1], weights_only=True)["state"]["online"]
    first = torch.load(snaps[0][1], weights_only=True)["state"]["online"]
    assert all(torch.equal(final[k], last[k]) for k in final)
    assert not all(torch.equal(final[k], first[k]) for k in final)
    ev = greedy_evaluation.evaluate(setup, quiet=True, plot=True)
    assert [int(r["rollout"]) for r in ev.rows] == [r for r, _ in snaps]
    assert all(int(r["episodes"]) == 2 for r in ev.rows)
    assert ev.episodes_run == len(snaps) * 2 + 4 * 2
    assert len(ev.reference) == 4 and sum(int(r["dv"]) for r in ev.reference) == 1
    assert sum(int(r["best"]) for r in ev.reference) == 1
    assert ev.curve_path is not None and ev.curve_path.stat().st_size > 0
    with open(ev.log_path, newline="") as fh:
        assert list(csv.DictReader(fh))[0].keys() == set(greedy_evaluation.EVAL_COLUMNS)
    # Held-out seeds, the same for every snapshot and the reference.
    from navtuner_cli.experiment.ledger import Ledger

    runs = setup.out_dir.parents[2]
    ref_dirs = list((runs / "greedy_reference").iterdir())
    for d in [*sorted((setup.out_dir.parent.parent / "greedy_eval").iterdir()), *ref_dirs]:
        with Ledger(d, create=False) as ledger:
            assert {r["spec"]["seed"] for r in ledger.records()} == {90000, 90001}
    # A second call runs nothing new.
    assert greedy_evaluation.evaluate(setup, quiet=True, plot=False).episodes_run == 0


def test_rollout_seeds_are_fixed_by_index():
    assert rollout_seeds(0, 3) == rollout_seeds(0, 3)
    assert len({rollout_seeds(0, i)[0] for i in range(50)}) == 50
    assert rollout_seeds(1, 3) != rollout_seeds(0, 3)


def test_warm_start_needs_best_values(tmp_path, nothing_shipped):
    with pytest.raises(NavTunerError, match="best_values"):
        prepare(["tuner=dqn_2d_warm", f"paths.runs_dir={tmp_path}"])


def test_warm_start_clones_the_best_values(tmp_path):
    table = {
        "version": 1,
        "rhos": [0.75, 1.0, 1.25, 1.5],
        "parameters": {
            "max_depth": {"best": [1.5, 2.5, 3.5, 4.0], "candidates": []},
            "planner_frequency": {"best": [1.0, 0.5, 0.25, 0.25], "candidates": []},
        },
    }
    path = tmp_path / "bv" / "best_values.json"
    path.parent.mkdir()
    path.write_text(json.dumps(table))
    warm = [o.replace("dqn_2d_scratch", "dqn_2d_warm") for o in TINY]
    setup = prepare([*warm, "tuner.dqn.rollouts=2", "tuner.dqn.warm_rollouts=1", f"tuner.best_values={path}", f"paths.runs_dir={tmp_path}"])
    summary = train(setup, plot=False)
    rows = _rows(summary.log_path)
    assert len(rows) == 2 and rows[0]["loss"] != ""
    full, _ = checkpoint.load(setup.out_dir / "train_state.pt", {"kind": "dqn"})
    labels = np.asarray(full["labels"]["idx"])
    # Labels only from the warm rollout; each is a best-value bin pair of the table
    # or the planner defaults where the density is unknown.
    assert len(labels) == int(rows[0]["steps"])
    allowed = {(P.bin_index("max_depth", d), P.bin_index("planner_frequency", f)) for d, f in zip(*[table["parameters"][n]["best"] for n in P.SPACE_2D], strict=True)}
    allowed.add(tuple(P.encode(P.DEFAULTS, P.SPACE_2D)))
    assert {tuple(x) for x in labels} <= allowed


def test_greedy_episodes_that_raised_run_again_and_stop_the_curve(tmp_path, monkeypatch):
    from types import SimpleNamespace

    from navtuner_cli.errors import NavTunerError
    from navtuner_cli.experiment import sweep
    from navtuner_cli.pipelines import greedy_evaluation

    seen = []

    def plan_sweep(overrides, **kw):
        seen.append(kw.get("retry_errors"))
        return SimpleNamespace(todo=[1, 2, 3], executor=None)

    monkeypatch.setattr(sweep, "plan_sweep", plan_sweep)
    monkeypatch.setattr(sweep, "execute", lambda p, **kw: SimpleNamespace(errors=2, run_dir="d"))
    with pytest.raises(NavTunerError, match="2 greedy-evaluation episodes raised"):
        greedy_evaluation._run([], tmp_path, True)
    assert seen == [True]  # a curve point does not silently rest on fewer episodes
    monkeypatch.setattr(sweep, "execute", lambda p, **kw: SimpleNamespace(errors=0, run_dir="d"))
    assert greedy_evaluation._run([], tmp_path, True) == 3
