"""The per-episode chooser: its known-answer problem, its decision rule, the training
pipeline on recorded runs, the tuner that holds its choice, and the command line."""

from __future__ import annotations

import dataclasses
import json
import sys
from pathlib import Path

import numpy as np
import pytest

from navtuner_cli.errors import NavTunerError
from navtuner_cli.learn import chooser as C
from navtuner_cli.learn import known_answer as K
from navtuner_cli.learn.dataset import encode_samples
from navtuner_cli.params import DEFAULTS
from navtuner_cli.policy import library as lib_file
from navtuner_cli.spec import TunerSpec
from tests.analysis.conftest import make_episode, write_run

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "commands"))
from cli_run import run_cli  # noqa: E402


def test_the_chooser_solves_its_known_answer_problem():
    x, y, _ = K.member_choice(800, seed=0)
    xt, yt, right = K.member_choice(2000, seed=1)
    model, metrics, history = C.train(x, y, C.ChooserSettings(), seed=0)
    picks = model.choose(xt)
    assert (picks == right).mean() > 0.95
    got = C.outcome_of(picks, yt)
    # member 0 alone: (0.95 + 3 * 0.6) / 4 = 0.69; reading the sector: 0.95
    assert got["sr_member0"] == pytest.approx(0.69, abs=0.03)
    assert got["sr_chosen"] > 0.92
    assert metrics["validation"]["n"] == 200 and history[0]["epoch"] == 0


def test_a_chooser_without_signal_learns_nothing_to_pick():
    # the same outcomes, egocircles that carry no context: no member beats member 0
    x, y, _ = K.member_choice(800, seed=0)
    rng = np.random.default_rng(5)
    x = rng.random(x.shape).astype(np.float32)
    model, _, _ = C.train(x, y, C.ChooserSettings(margin=0.05), seed=0)
    xt, yt, _ = K.member_choice(1000, seed=1)
    picks = model.choose(rng.random(xt.shape).astype(np.float32))
    assert (picks == 0).mean() > 0.9


def test_choose_keeps_member_0_unless_another_is_higher_by_the_margin():
    p = np.array([[0.5, 0.6, 0.1], [0.5, 0.52, 0.1], [0.7, 0.2, 0.71], [0.5, 0.5, 0.5]])
    assert C.choose(p).tolist() == [1, 1, 2, 0]
    assert C.choose(p, margin=0.05).tolist() == [1, 0, 0, 0]


def test_split_is_disjoint_complete_and_seeded():
    tr, va = C.split(100, 0.25, seed=3)
    assert len(va) == 25 and not set(tr) & set(va) and sorted([*tr, *va]) == list(range(100))
    assert C.split(100, 0.25, seed=3)[1].tolist() == va.tolist()
    assert C.split(100, 0.25, seed=4)[1].tolist() != va.tolist()
    with pytest.raises(NavTunerError):
        C.split(1, 0.25, seed=0)


def test_train_refuses_one_member_and_mismatched_shapes():
    x, y, _ = K.member_choice(40, k=2, seed=0)
    with pytest.raises(NavTunerError, match="at least 2"):
        C.train(x, y[:, :1], C.ChooserSettings(epochs=1), seed=0)
    with pytest.raises(NavTunerError):
        C.train(x[:30], y, C.ChooserSettings(epochs=1), seed=0)


# -------------------------------------------------------- recorded runs -> library -> tuner

MEMBERS = {  # context (seed % 3) -> which member succeeds
    "m_a": ((), {0, 1}),  # best single: 2 of 3 contexts
    "m_b": ((("max_depth", 1.5),), {2}),  # the complement
    "m_c": ((("inflation_dist", 0.8),), {1}),  # adds nothing to m_a
}


def _ego(context: int, rng) -> np.ndarray:
    e = np.clip(0.3 + 0.1 * rng.standard_normal(512), 0, 1)
    e[context * 512 // 3 : (context + 1) * 512 // 3] = 1.0
    return e


def _runs(tmp_path: Path, seeds: int = 120) -> list[Path]:
    rng = np.random.default_rng(0)
    runs = []
    for name, (params, wins) in MEMBERS.items():
        eps = []
        for seed in range(seeds):
            spec, result = make_episode(
                fraction=1.0, rho=0.75, seed=seed, params=dict(params), tuner=name, kind="fixed",
                outcome="success" if seed % 3 in wins else "collision",
            )  # fmt: skip
            samples = [{"t": t, "pose": [0, 0, 0], "egocircle": _ego(seed % 3, rng),
                        "scan": np.full(128, 2.0), "params": DEFAULTS} for t in (4.0, 2.0)]  # fmt: skip
            result.extra["samples"] = encode_samples(samples, 512, 128)
            eps.append(({}, spec, result))
        runs.append(write_run(tmp_path / f"family_{name}", eps))
    return runs


def test_library_build_and_chooser_training_from_the_command_line(tmp_path, capsys):
    runs = _runs(tmp_path)
    out = tmp_path / "lib" / "library.json"
    code, text, err = run_cli(["library", "build", *map(str, runs), "--out", str(out), "--k", "3"], capsys)
    assert code == 0, err
    table = lib_file.read(out)
    assert lib_file.member_names(table) == ["m_a", "m_b"]  # m_c adds nothing
    assert "best single 66.7 %" in text and "best-of-2 100.0 %" in text
    code, text, _ = run_cli(["library", "show", str(out)], capsys)
    assert code == 0 and "1 m_b: SR 33.3 %" in text

    train = tmp_path / "train_chooser"
    code, text, err = run_cli(
        ["library", "train-chooser", str(out), "--name", "chooser", "--seed", "1", "--out", str(train)],
        capsys,
    )
    assert code == 0, err
    metrics = json.loads((train / "metrics.json").read_text())
    assert metrics["train_seed"] == 1 and metrics["validation"]["sr_chosen"] == pytest.approx(1.0)
    assert (train / "history.csv").read_text().startswith("epoch,")
    assert "held-out 30 problems: chosen 100.0 %, member 0 " in text
    cv = metrics["cross_validated"]  # the egocircle tells m_b's problems apart
    assert cv["outcome"]["n"] == 120 and cv["auc_discordant"][0] > 0.9
    assert "4-fold out of sample, all 120 problems" in text

    # the tuner: member 0 until its first call, then the member picked there, held
    from navtuner_cli.tuners.registry import make_tuner

    tuner = make_tuner(TunerSpec(name="chooser", kind="chooser"), runs_dir=train)
    spec, _ = make_episode(fraction=1.0, rho=0.75, seed=0)
    from navtuner_cli.tuners.base import Observation, TunerContext

    ctx = TunerContext(spec=spec, world=None, params=DEFAULTS, rng=np.random.default_rng(0))
    first = tuner.reset(ctx)
    assert first.max_depth == DEFAULTS.max_depth  # m_a holds the defaults
    rng = np.random.default_rng(1)

    def obs(context):
        return Observation(t=2.0, pose=np.zeros(3), egocircle=_ego(context, rng),
                           scan=np.full(128, 2.0), params=first)  # fmt: skip

    assert tuner.act(obs(2)).max_depth == 1.5  # m_b where m_a fails
    assert tuner.act(obs(0)).max_depth == 1.5  # held
    assert tuner.record() == {"member": "m_b", "member_index": 1}
    tuner.reset(ctx)
    assert tuner.record()["member"] == "m_a"  # no decision yet: member 0
    assert tuner.act(obs(0)).max_depth == DEFAULTS.max_depth


def test_an_episode_records_the_member_and_the_analysis_counts_the_choices(tmp_path):
    import analysis
    from analysis import library

    eps = []
    for seed, (member, ok) in enumerate([("m_a", 1), ("m_a", 0), ("m_b", 1), ("m_a", 1)]):
        spec, result = make_episode(fraction=1.0, rho=0.75, seed=seed, tuner="chooser",
                                    kind="chooser", outcome="success" if ok else "collision")  # fmt: skip
        result.extra["tuner"] = {"member": member, "member_index": int(member == "m_b")}
        eps.append(({}, spec, result))
    eps.append(({}, *make_episode(fraction=1.0, rho=0.75, seed=0)))  # DV: no member
    # A DQN over library members records its decisions per member: the member of an
    # episode is the one it held most (a tie: the first in library order).
    for seed, counts in enumerate([{"m_a": 1, "m_b": 4}, {"m_a": 2, "m_b": 2}]):
        spec, result = make_episode(fraction=1.0, rho=0.75, seed=seed, tuner="dqn_library")
        result.extra["tuner"] = {"members": counts}
        eps.append(({}, spec, result))
    run = write_run(tmp_path / "c", eps)
    t = library.choices(analysis.load([run])).set_index("tuner")
    assert len(t) == 2
    r = t.loc["chooser"]
    assert r["n"] == 4
    assert r["m_a"] == pytest.approx(0.75) and r["m_b"] == pytest.approx(0.25)
    assert r["sr m_a"] == pytest.approx(2 / 3) and r["sr m_b"] == pytest.approx(1.0)
    assert t.loc["dqn_library", "m_a"] == pytest.approx(0.5) and t.loc["dqn_library", "m_b"] == pytest.approx(0.5)

    # The report draws it as its own section, in % of episodes.
    from analysis import report

    rep = report.build([run], tmp_path / "report")
    text = (tmp_path / "report" / "library_choices.md").read_text()
    assert "m_a held (%)" in text and "SR when m_b held (%)" in text and "75.0" in text
    assert not any(n.startswith("Library choices") for n in rep.notes)
    # The DQN's decisions per member: 5 + 4 decisions, 3 of them member 0's; both
    # episodes left member 0 (DV's episode has no decisions to count).
    dec = library.decisions(analysis.load([run])).set_index("tuner")
    assert list(dec.index) == ["dqn_library"]
    assert dec.loc["dqn_library", "m_a"] == pytest.approx(3 / 9) and dec.loc["dqn_library", "switched"] == 1.0
    assert "switched (%)" in (tmp_path / "report" / "library_decisions.md").read_text()


def test_library_and_chooser_errors_are_one_line_exit_2(tmp_path, capsys):
    code, _, err = run_cli(["library", "build", str(tmp_path / "nope")], capsys)
    assert code == 2 and "no run folder" in err and len(err.strip().splitlines()) == 1
    bad = tmp_path / "library.json"
    bad.write_text(json.dumps({"format": "navtuner-library/1", "members": []}))
    code, _, err = run_cli(["library", "show", str(bad)], capsys)
    assert code == 2 and "no members" in err
    code, _, err = run_cli(["library", "train-chooser", str(bad), "--arch", "rnn"], capsys)
    assert code == 2 and "--arch" in err
    assert not (tmp_path / "runs").exists()


def test_the_chooser_tuner_refuses_another_observation_size(tmp_path):
    runs = _runs(tmp_path, seeds=30)
    from navtuner_cli.pipelines.chooser_training import train
    from navtuner_cli.pipelines.library import build

    _, path = build(runs, k=2, min_gain=0.0, out=tmp_path / "library.json")
    train(path, "chooser", 0, tmp_path / "t", C.ChooserSettings(epochs=2))
    from navtuner_cli.tuners.base import TunerContext
    from navtuner_cli.tuners.registry import make_tuner

    tuner = make_tuner(TunerSpec(name="chooser", kind="chooser"), runs_dir=tmp_path / "t")
    spec, _ = make_episode(fraction=1.0, rho=0.75, seed=0)
    spec = dataclasses.replace(spec, planner=dataclasses.replace(spec.planner, egocircle_bins=256))
    with pytest.raises(NavTunerError, match="reads 512 egocircle values"):
        tuner.reset(TunerContext(spec=spec, world=None, params=DEFAULTS, rng=np.random.default_rng(0)))


def test_a_real_episode_keeps_the_member_its_chooser_held(tmp_path):
    sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tuners"))
    from tuner_helpers import save_chooser

    from navtuner_cli.config import load_spec
    from navtuner_cli.experiment.episode import run_episode

    model = save_chooser(tmp_path / "m" / "model.pt")
    r = run_episode(load_spec(["tuner=chooser", f"tuner.model={model}", "seed=3", "episode.timeout=5"]))
    assert r.extra["tuner"]["member"] in ("a", "b")
    # the applied parameters after 2 s are the member's, all seven of them
    held = r.param_trace[-1]
    want = {"a": DEFAULTS.max_depth, "b": 1.5}[r.extra["tuner"]["member"]]
    assert held["max_depth"] == want


def test_auc_by_hand_and_cross_validation_tells_signal_from_none():
    assert C.auc(np.array([0.1, 0.4, 0.35, 0.8]), np.array([0, 0, 1, 1], bool)) == pytest.approx(0.75)
    assert C.auc(np.array([1.0, 1.0]), np.array([1, 0], bool)) == pytest.approx(0.5)
    assert np.isnan(C.auc(np.array([0.1, 0.2]), np.array([1, 1], bool)))
    x, y, _ = K.member_choice(400, k=3, seed=0)
    cv = C.cross_validated(x, y, C.ChooserSettings(), seed=0, folds=4)
    # the best any score reaches here is below 1 (labels are noisy): about 0.9
    assert min(cv["auc_discordant"]) > 0.8 and cv["outcome"]["n"] == 400
    rng = np.random.default_rng(2)
    noise = C.cross_validated(rng.random(x.shape).astype(np.float32), y, C.ChooserSettings(), seed=0)
    assert max(abs(a - 0.5) for a in noise["auc_discordant"]) < 0.15
