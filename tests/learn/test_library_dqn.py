"""A DQN whose actions are library members (space library): the action codec, the
known-answer problems with one branch of K members, the exploring rollout's
member-0 expert, and a checkpoint that keeps its library."""

from __future__ import annotations

import numpy as np
import pytest
import torch

from navtuner_cli import params as P
from navtuner_cli.errors import NavTunerError
from navtuner_cli.learn import known_answer as K
from navtuner_cli.policy import actions
from navtuner_cli.policy.networks import build_inputs, params_indices


def default_tuner(preset="dqn_2d_scratch"):
    from navtuner_cli.config import compose, episode_spec

    return episode_spec(compose([f"tuner={preset}"])).tuner


def test_bins_codec_is_the_bin_input_and_decoding_of_before():
    codec = actions.Bins(P.SPACE_2D)
    params = P.DEFAULTS
    cur = codec.current(params)
    np.testing.assert_array_equal(cur, params_indices(params, P.SPACE_2D))
    obs = np.linspace(0, 1, 512, dtype=np.float32)
    np.testing.assert_array_equal(codec.inputs(obs, cur), build_inputs(obs, cur, P.SPACE_2D))
    assert codec.decode(np.array([0, 0]), params) == P.decode([0, 0], P.SPACE_2D, base=params)
    assert codec.start(params) is params and codec.extra_meta() == {}
    with pytest.raises(NavTunerError, match="unknown tuned parameter"):
        actions.Bins(["max_depth", "no_such"])


def test_members_codec_maps_members_to_one_branch():
    table = K.member_library(4)
    codec = actions.Members(table)
    assert codec.names == ("member",) and codec.sizes == [4]
    members = [P.from_mapping(m["params"]) for m in table["members"]]
    assert codec.start(P.DEFAULTS) == members[0]  # an episode starts on member 0
    for j, m in enumerate(members):
        assert codec.current(m).tolist() == [j]
        assert codec.decode(np.array([j]), P.DEFAULTS) == m
    # a value between members: the nearest member
    between = P.from_mapping({**table["members"][2]["params"], "max_depth": 0.5 * (
        P.BINS["max_depth"][2] + P.BINS["max_depth"][3]) + 0.01})  # fmt: skip
    assert codec.current(between).tolist() == [3]
    x = codec.inputs(np.zeros(512, np.float32), np.array([3]))
    assert x.shape == (513,) and x[-1] == pytest.approx(1.0)
    xs = codec.inputs(np.zeros((5, 512), np.float32), np.array([[0], [1], [2], [3], [3]]))
    np.testing.assert_allclose(xs[:, -1], [0, 1 / 3, 2 / 3, 1, 1])
    with pytest.raises(NavTunerError, match="member 4"):
        codec.decode(np.array([4]), P.DEFAULTS)
    assert actions.from_meta(codec.extra_meta()).member_names == codec.member_names
    assert isinstance(actions.from_meta({"names": list(P.SPACE_7D)}), actions.Bins)


def test_library_space_needs_a_library_and_a_dqn():
    from navtuner_cli.spec import TunerSpec
    from navtuner_cli.tuners.registry import check_spec

    with pytest.raises(NavTunerError, match="tuner.library"):
        actions.for_space("library")
    with pytest.raises(NavTunerError, match="for dqn tuners"):
        check_spec(TunerSpec(name="c", kind="classifier", space="library"))
    assert check_spec(TunerSpec(name="d", kind="dqn", space="library")).space == "library"


def test_default_dqn_picks_the_right_member_of_a_contextual_bandit():
    """The known-answer problem with the real input (512-bin egocircle plus the held
    member) and the real action shape of a 4-member library (one branch of 4)."""
    torch.set_num_threads(1)
    tuner = default_tuner()
    codec = actions.Members(K.member_library(4))
    p = K.ContextualBandit(codec, seed=0)
    assert p.sizes.tolist() == [4] and sorted(p.best[:, 0].tolist()) == [0, 1, 2, 3]
    agent = K.make_agent(p, tuner.dqn, hidden=tuner.hidden, seed=0)
    assert agent.net_cfg["heads"] == [4] and agent.n_in == 513
    c = K.run(p, agent, 6000, eval_every=1000, seed=0)
    assert c.space == "members"
    assert c.first_reaching(0.95) is not None and c.rate[-1] >= 0.95, c.rate


def test_default_dqn_picks_members_when_the_reward_comes_late():
    """3 decisions per episode, the reward at the end only, 10000 decisions (the bin
    test's budget and level; about 30 s); learning switched off, the same run stays
    far from the level."""
    torch.set_num_threads(1)
    tuner = default_tuner()
    codec = actions.Members(K.member_library(4))
    p = K.DelayedReward(codec, seed=1, horizon=3)
    agent = K.make_agent(p, tuner.dqn, hidden=tuner.hidden, seed=0)
    c = K.run(p, agent, 10000, eval_every=1000, seed=0)
    assert c.first_reaching(0.85) is not None and c.rate[-1] >= 0.85, c.rate
    frozen = K.make_agent(p, tuner.dqn, hidden=tuner.hidden, seed=0)
    frozen.observe = lambda *a, **k: None
    c = K.run(p, frozen, 2000, eval_every=1000, seed=0)
    assert max(c.rate) < 0.6, c.rate


def test_agent_checkpoint_keeps_its_library(tmp_path):
    from navtuner_cli.learn.dqn import DQNAgent

    tuner = default_tuner()
    table = K.member_library(3)
    agent = DQNAgent("mlp", 512, actions.Members(table), tuner.dqn, hidden=(16,), seed=0)
    state = agent.policy_state()
    codec = actions.from_meta(state)
    assert isinstance(codec, actions.Members) and codec.member_names == ["member_0", "member_1", "member_2"]
    bins = actions.from_meta(DQNAgent("mlp", 512, P.SPACE_2D, tuner.dqn, hidden=(16,)).policy_state())
    assert isinstance(bins, actions.Bins) and bins.names == P.SPACE_2D
    path = agent.save(tmp_path / "m.pt", "library", "egocircle", include_buffer=False)
    again = DQNAgent.load(path, tuner.dqn)
    assert again.names == ("member",) and again.actions.member_names == codec.member_names
    for a, b in zip(agent.online.parameters(), again.online.parameters(), strict=True):
        assert torch.equal(a, b)


TINY = [
    "tuner=dqn_library",
    "tuner.dqn.rollouts=3",
    "tuner.dqn.warm_rollouts=1",
    "tuner.dqn.actors=1",
    "tuner.dqn.episode_timeout=6",
    "tuner.dqn.learning_starts=2",
    "tuner.dqn.train_every=1",
    "tuner.dqn.batch_size=4",
    "tuner.dqn.eval_every=0",
    "tuner.dqn.checkpoint_every=3",
    "tuner.hidden=[16]",
]


def test_a_library_training_clones_member_0_then_its_tuner_picks_members(tmp_path):
    import json

    from navtuner_cli.config import compose, episode_spec
    from navtuner_cli.experiment.episode import simulate
    from navtuner_cli.pipelines.dqn_training import prepare, train
    from navtuner_cli.policy import checkpoint
    from navtuner_cli.tuners.registry import make_tuner

    table = K.member_library(3)
    lib_path = tmp_path / "library.json"
    lib_path.write_text(json.dumps(table))
    with pytest.raises(NavTunerError, match="no tuner.library"):
        prepare([*TINY, "tuner.library=", f"paths.runs_dir={tmp_path}"])
    notes = []
    setup = prepare([*TINY, f"tuner.library={lib_path}", f"paths.runs_dir={tmp_path}"], note=notes.append)
    assert setup.expert_table == {"member": 0} and "3 members" in notes[0]
    # The members, not the file's path, are in the config hash.
    moved = tmp_path / "elsewhere.json"
    moved.write_text(lib_path.read_text())
    assert prepare([*TINY, f"tuner.library={moved}", f"paths.runs_dir={tmp_path}"]).config_hash == setup.config_hash
    summary = train(setup, plot=False)
    assert summary.rollouts == 3
    full, meta = checkpoint.load(setup.out_dir / "train_state.pt", {"kind": "dqn"})
    labels = np.asarray(full["labels"]["idx"])
    assert labels.shape[1] == 1 and len(labels) > 0 and set(labels[:, 0].tolist()) == {0}
    actions_taken = np.asarray(full["agent"]["buffer"]["actions"])
    assert actions_taken.shape[1] == 1 and actions_taken.max() < 3
    assert meta["names"] == ["member"] and meta["library"]["members"][1]["name"] == "member_1"

    # The trained model as a tuner, without tuner.library: it reads its own library.
    spec = episode_spec(compose(["tuner=dqn_library", "tuner.library=", f"tuner.model={summary.model_path}",
                                 "episode.timeout=7"]))  # fmt: skip
    tuner = make_tuner(spec.tuner, tmp_path)
    run = simulate(spec, tuner)
    said = run.result.extra["tuner"]["members"]
    assert sorted(said) == ["member_0", "member_1", "member_2"] and sum(said.values()) == 3
    members = [P.from_mapping(m["params"]) for m in table["members"]]
    assert tuner.actions.start(P.DEFAULTS) == members[0]
