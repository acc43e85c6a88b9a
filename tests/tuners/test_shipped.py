"""The tuner files shipped with the package: the manifest, the lookup order, the
weights-only copy and the study's own-models rule."""

import dataclasses
import json

import numpy as np
import pytest
import torch
from tuner_helpers import context, empty_shipped_folder, observation, save_supervised

from navtuner_cli import params as P
from navtuner_cli.errors import NavTunerError
from navtuner_cli.policy import shipped
from navtuner_cli.spec import DQNSpec, EpisodeSpec, TunerSpec
from navtuner_cli.tuners import lookup
from navtuner_cli.tuners.learned import DQNTuner, SupervisedTuner

DQN_7D = TunerSpec(name="dqn_7d", kind="dqn", space="7d")
PROVENANCE = dict(trained_by="navtuner reproduce --scale paper", seeds=[3], commit="ab" * 20)


@pytest.fixture
def folder(tmp_path, monkeypatch):
    return empty_shipped_folder(tmp_path, monkeypatch)


def trained_dqn(path, space="7d", seed=0, study=None):
    """A DQN checkpoint as a training leaves it: target net, optimiser, counters and,
    here, the replay buffer too (with a transition in it)."""
    from navtuner_cli.learn import known_answer as K
    from navtuner_cli.learn.dqn import DQNAgent
    from navtuner_cli.policy import actions

    names = actions.Members(K.member_library(3)) if space == "library" else P.space(space)
    agent = DQNAgent("mlp", 512, names, DQNSpec(buffer_size=16), hidden=[32, 16],
                     circular=True, seed=seed)  # fmt: skip
    n_in = agent.n_in
    agent.buffer.add(np.zeros(n_in, np.float32), np.zeros(len(agent.names), np.int64), 1.0,
                     np.zeros(n_in, np.float32), False)  # fmt: skip
    extra = {"seed": seed, "train_name": "train_x", "data": "/home/someone/runs/x"}
    if study:
        extra["study"] = study
    agent.save(path, space=space, observation="egocircle", include_buffer=True, **extra)
    return path


def ship_dqn(tmp_path, preset="dqn_7d", **kw):
    src = trained_dqn(tmp_path / "train" / "model.pt", **kw)
    return shipped.add(src, preset=preset, kind="dqn", **PROVENANCE), src


# --- the manifest --------------------------------------------------------------------


def test_the_committed_folder_is_valid():
    shipped.check()  # every listed file present with its sha256, nothing unlisted


@pytest.mark.parametrize(
    "data, words",
    [
        ({"version": 2, "files": []}, "version 1"),
        ({"version": 1, "files": {}}, "'files' must be a list"),
        ({"version": 1, "files": [{"path": "best_values.json"}]}, "lacks preset"),
        ({"version": 1, "files": [{"bogus": 1}]}, "lacks path"),
    ],
)
def test_a_malformed_manifest_is_one_line(folder, data, words):
    (folder / "manifest.json").write_text(json.dumps(data))
    with pytest.raises(NavTunerError, match=words) as err:
        shipped.read_manifest()
    assert "\n" not in str(err.value)


def test_entries_are_checked_field_by_field(folder, tmp_path):
    entry, _ = ship_dqn(tmp_path)
    good = json.loads((folder / "manifest.json").read_text())
    assert good["version"] == 1 and [e["path"] for e in good["files"]] == [entry.path]
    for change, words in [
        ({"path": "models/other/model.pt"}, "must be at models/dqn_7d/model.pt"),
        ({"sha256": "xyz"}, "not a sha256"),
        ({"seeds": "3"}, "seeds must be a list"),
        ({"kind": "fixed"}, "reads no file"),
        ({"held_out": 0.8}, "held_out must be a dict"),
        ({"extra": 1}, "unknown fields extra"),
    ]:
        bad = {**good, "files": [{**good["files"][0], **change}]}
        (folder / "manifest.json").write_text(json.dumps(bad))
        with pytest.raises(NavTunerError, match=words):
            shipped.read_manifest()
    twice = {**good, "files": good["files"] * 2}
    (folder / "manifest.json").write_text(json.dumps(twice))
    with pytest.raises(NavTunerError, match="listed twice"):
        shipped.read_manifest()


def test_a_missing_or_changed_file_is_refused_with_one_line(folder, tmp_path):
    entry, _ = ship_dqn(tmp_path)
    path = folder / entry.path
    assert lookup.find_model(DQN_7D, tmp_path / "empty").path == path
    data = bytearray(path.read_bytes())
    data[-1] ^= 0xFF
    path.write_bytes(bytes(data))
    with pytest.raises(NavTunerError, match=r"does not match its manifest: sha256") as err:
        lookup.find_model(DQN_7D, tmp_path / "empty")
    assert str(path) in str(err.value) and "\n" not in str(err.value)
    path.unlink()
    with pytest.raises(NavTunerError, match=r"is listed in .*manifest.json but missing"):
        lookup.find_model(DQN_7D, tmp_path / "empty")
    with pytest.raises(NavTunerError, match="missing"):
        shipped.check()


def test_an_unlisted_file_is_never_used_and_check_names_it(folder, tmp_path):
    stray = trained_dqn(folder / "models" / "dqn_7d" / "model.pt")
    with pytest.raises(NavTunerError, match="no trained model for tuner 'dqn_7d'.*nor shipped"):
        lookup.find_model(DQN_7D, tmp_path / "empty")
    with pytest.raises(NavTunerError, match=f"{stray} is in the shipped folder but not in"):
        shipped.check()


# --- the lookup order -------------------------------------------------------------------


def test_shipped_model_is_found_in_an_empty_runs_folder_and_named(folder, tmp_path):
    entry, _ = ship_dqn(tmp_path)
    spec, found = lookup.locate(DQN_7D, tmp_path / "runs")
    assert spec.model == str((folder / "models/dqn_7d/model.pt").resolve())
    assert found.source == (
        "shipped, trained by navtuner reproduce --scale paper at abababababab"
    )
    assert found.line("dqn_7d") == (
        f"tuner dqn_7d: model {folder / 'models/dqn_7d/model.pt'} "
        "(shipped, trained by navtuner reproduce --scale paper at abababababab)"
    )
    # only the preset's own model: another DQN preset finds nothing shipped
    with pytest.raises(NavTunerError, match="no trained model for tuner 'dqn_2d_warm'"):
        lookup.find_model(TunerSpec(name="dqn_2d_warm", kind="dqn"), tmp_path / "runs")


def test_runs_folder_wins_over_shipped_and_explicit_over_both(folder, tmp_path):
    ship_dqn(tmp_path)
    runs = tmp_path / "runs"
    mine = trained_dqn(runs / "train_dqn_7d" / "models" / "dqn_7d" / "model.pt")
    found = lookup.find_model(DQN_7D, runs)
    assert (found.path, found.source) == (mine, "runs folder")
    explicit = TunerSpec(name="dqn_7d", kind="dqn", space="7d", model=str(tmp_path / "x.pt"))
    found = lookup.find_model(explicit, runs)
    assert (found.path, found.source) == (tmp_path / "x.pt", "tuner.model")


def test_shipped_off_finds_nothing_shipped(folder, tmp_path):
    ship_dqn(tmp_path)
    with pytest.raises(NavTunerError, match=r"shipped models are off here"):
        lookup.find_model(DQN_7D, tmp_path / "runs", shipped=False)


def test_shipped_values_files_serve_oracle_and_static(folder, tmp_path):
    from tuner_helpers import write_table

    src = write_table(tmp_path / "collect" / "best_values.json")
    entry = shipped.add(src, preset="oracle", kind="oracle", **PROVENANCE)
    assert entry.path == "best_values.json"
    spec, found = lookup.locate(TunerSpec(name="oracle", kind="oracle"), tmp_path / "runs")
    assert spec.best_values == str((folder / "best_values.json").resolve())
    assert found.line("oracle").startswith(f"tuner oracle: best values {folder}")
    assert (folder / "best_values.json").read_bytes() == src.read_bytes()
    with pytest.raises(NavTunerError, match=r"no static_best.json under"):
        lookup.locate(TunerSpec(name="static", kind="static"), tmp_path / "runs")
    (tmp_path / "bad.json").write_text("{}")
    with pytest.raises(NavTunerError, match="invalid"):  # a values file is read before it ships
        shipped.add(tmp_path / "bad.json", preset="oracle", kind="oracle", **PROVENANCE)


# --- weights only --------------------------------------------------------------------------


def _observations(n=12, space="7d"):
    rng = np.random.default_rng(1)
    names = P.space(space)
    for _ in range(n):
        values = {k: P.bin_value(k, int(rng.integers(len(P.BINS[k])))) for k in names}
        yield observation(egocircle=rng.uniform(0.2, 5.0, 512),
                          params=P.DEFAULTS.replace(**values))  # fmt: skip


def test_a_shipped_dqn_is_weights_only_and_acts_the_same(folder, tmp_path):
    entry, src = ship_dqn(tmp_path)
    raw = torch.load(src, weights_only=True)
    assert {"optimizer", "target", "buffer", "counters"} <= set(raw["state"])
    dest = folder / entry.path
    payload = torch.load(dest, weights_only=True)
    assert set(payload["state"]) == {"online"}
    assert not {"dqn", "rollouts", "epsilon", "data", "train_name"} & set(payload["meta"])
    assert dest.stat().st_size < src.stat().st_size
    assert entry.sha256 == shipped.sha256(dest) and entry.seeds == [3]
    a = DQNTuner(TunerSpec(name="dqn_7d", kind="dqn", space="7d", model=str(src)))
    b = DQNTuner(TunerSpec(name="dqn_7d", kind="dqn", space="7d", model=str(dest)))
    ctx = context(EpisodeSpec())
    a.reset(ctx), b.reset(ctx)
    acts = [(a.act(o), b.act(o)) for o in _observations()]
    assert all(x == y for x, y in acts)
    assert len({x for x, _ in acts}) > 1  # the observations do tell the actions apart


def test_a_shipped_dqn_over_library_members_keeps_its_library(folder, tmp_path):
    entry, src = ship_dqn(tmp_path, preset="dqn_library", space="library")
    dest = folder / entry.path
    assert torch.load(dest, weights_only=True)["meta"]["library"]["members"][2]["name"] == "member_2"
    spec = TunerSpec(name="dqn_library", kind="dqn", space="library")
    a = DQNTuner(dataclasses.replace(spec, model=str(src)))
    b = DQNTuner(dataclasses.replace(spec, model=str(dest)))
    ctx = context(EpisodeSpec())
    assert a.reset(ctx) == b.reset(ctx)  # both start on member 0
    obs = list(_observations(space="7d"))
    assert [a.act(o) for o in obs] == [b.act(o) for o in obs]


def test_a_shipped_supervised_model_acts_the_same(folder, tmp_path):
    src = tmp_path / "collect" / "models" / "classifier_mlp" / "model.pt"
    save_supervised(src, space="2d")
    entry = shipped.add(src, preset="classifier_mlp", kind="classifier", **PROVENANCE)
    dest = folder / entry.path
    assert set(torch.load(dest, weights_only=True)["state"]) == {"net"}
    spec = TunerSpec(name="classifier_mlp", kind="classifier", space="2d")
    a = SupervisedTuner(dataclasses.replace(spec, model=str(src)))
    b = SupervisedTuner(spec, tmp_path / "empty")  # found through the shipped fallback
    assert b.path == dest
    ctx = context(EpisodeSpec())
    a.reset(ctx), b.reset(ctx)
    assert all(a.act(o) == b.act(o) for o in _observations(space="2d"))


def test_adding_again_replaces_the_entry(folder, tmp_path):
    first, _ = ship_dqn(tmp_path)
    second, _ = ship_dqn(tmp_path, seed=5)
    entries = shipped.read_manifest()
    assert [e.path for e in entries] == ["models/dqn_7d/model.pt"]
    assert entries[0].sha256 == second.sha256 != first.sha256
    shipped.check()


# --- a study's own models ------------------------------------------------------------------


def test_inside_a_study_a_model_of_another_study_is_refused(tmp_path):
    runs = tmp_path / "study"
    path = runs / "train_dqn_7d" / "models" / "dqn_7d" / "model.pt"
    trained_dqn(path, study="paper-000000000001")
    assert lookup.resolve(DQN_7D, runs, study="paper-000000000001").model == str(path.resolve())
    with pytest.raises(NavTunerError, match=r"trained by another study \(id paper-000000000001\)"):
        lookup.resolve(DQN_7D, runs, study="paper-000000000002")
    trained_dqn(path)  # no study recorded: trained outside any study
    with pytest.raises(NavTunerError, match="trained by no study, not by this one"):
        lookup.resolve(DQN_7D, runs, study="paper-000000000002")
    assert lookup.resolve(DQN_7D, runs).model  # outside a study, any model will do
