"""The study's baselines stage: the dominant setting of its own dqn_7d as a preset that
its evaluation runs beside the tuners."""

from __future__ import annotations

import pytest

from navtuner_cli import params as P
from navtuner_cli.errors import NavTunerError
from navtuner_cli.experiment.ledger import Ledger
from navtuner_cli.pipelines import study as R
from navtuner_cli.pipelines.study import plans as study_plans
from navtuner_cli.pipelines.study import runner as study_run

DV = {n: getattr(P.DEFAULTS, n) for n in P.NAMES}
HELD = {**DV, "max_depth": 5.0, "inflation_dist": 0.4}


@pytest.fixture
def smoke(tmp_path):
    return R.plan("smoke", tmp_path / "study", [f"paths.runs_dir={tmp_path / 'runs'}"])


def test_the_plan_derives_dqn_7d_mode_after_the_trainings_and_evaluates_it(smoke):
    names = [u.name for u in smoke.units]
    assert names.index("baselines/dqn_7d_mode") > names.index("dqn/dqn_7d")
    assert names.index("baselines/dqn_7d_mode") < names.index("evaluate/maze")
    assert smoke.evaluation["tuners"][-3:] == ["dqn_7d_mode", "dqn_7d_s1_mode", "dqn_7d_s2_mode"]
    ev = next(u for u in smoke.units if u.name == "evaluate/maze")
    # Before the stage has written its presets the evaluation has no extra config folder.
    assert not any(o.startswith("hydra.searchpath") for o in smoke.stage_overrides(ev))


def test_a_mode_of_a_preset_the_study_does_not_train_is_refused(tmp_path, monkeypatch):
    real = study_plans.load_yaml

    def scale(path):
        data = real(path)
        data["baselines"] = {"modes": ["dqn_9d"]}
        return data

    monkeypatch.setattr(study_plans, "load_yaml", scale)
    with pytest.raises(NavTunerError, match="dqn_9d is not a DQN preset the study trains"):
        R.plan("smoke", tmp_path / "s", [f"paths.runs_dir={tmp_path / 'runs'}"])


def test_the_stage_writes_the_preset_the_evaluation_then_composes(smoke):
    from navtuner_cli.config import load_spec

    greedy = smoke.out / "train_dqn_7d" / "greedy_eval" / "r000004"
    greedy.mkdir(parents=True)
    with Ledger(greedy) as ledger:
        for i in range(2):
            trace = [{"t": 0.0, **HELD}, {"t": 8.0, **DV}]  # HELD 8 s, DV 2 s
            ledger.record(f"k{i}", {}, {"seed": i}, {"time": 10.0, "param_trace": trace})
    unit = next(u for u in smoke.units if u.name == "baselines/dqn_7d_mode")
    line, measured = study_run._run_baselines(smoke, unit, True, "")
    assert line.startswith("dqn_7d_mode: d_LA 5") and "held 80.0 % of the time over 2" in line
    path = smoke.conf_dir / "tuner" / "dqn_7d_mode.yaml"
    assert path.is_file() and measured[0]["key"] == "baselines"
    ev = next(u for u in smoke.units if u.name == "evaluate/maze")
    ovs = smoke.stage_overrides(ev)
    assert f"hydra.searchpath=['file://{smoke.conf_dir}']" in ovs
    spec = load_spec([o for o in ovs if o.startswith("hydra.")] + ["tuner=dqn_7d_mode"])
    assert spec.tuner.kind == "fixed" and spec.tuner.name == "dqn_7d_mode"
    assert {n: spec.tuner.params[n] for n in P.NAMES} == HELD


def test_a_seed_variant_preset_trains_on_its_own_seed_under_its_own_name(tmp_path):
    from navtuner_cli.pipelines.dqn_training import prepare

    runs = f"paths.runs_dir={tmp_path}"
    base, s1 = prepare(["tuner=dqn_7d", runs]), prepare(["tuner=dqn_7d_s1", runs])
    assert (base.spec.seed, s1.spec.seed) == (0, 1)
    assert s1.out_dir == tmp_path / "train_dqn_7d_s1" / "models" / "dqn_7d_s1"
    # The preset's training seed wins over `seed`; otherwise `seed` is the training's.
    assert prepare(["tuner=dqn_7d_s1", "seed=5", runs]).spec.seed == 1
    assert prepare(["tuner=dqn_7d", "seed=5", runs]).spec.seed == 5
    assert base.spec.tuner.dqn.rollouts == s1.spec.tuner.dqn.rollouts == 4000


def test_train_seed_absent_leaves_every_key_as_it_was():
    from navtuner_cli.config import load_spec
    from navtuner_cli.spec import without_added_defaults

    spec = load_spec(["tuner=dqn_7d"])
    assert spec.tuner.dqn.train_seed is None
    assert "train_seed" not in without_added_defaults(spec.to_dict())["tuner"]["dqn"]
    assert load_spec(["tuner=dqn_7d_s1"]).key() != spec.key()


def _curve(root, preset, rows):
    d = root / f"train_{preset}" / "models" / preset
    d.mkdir(parents=True)
    lines = ["rollout,episodes,successes,sr,sr_lo,sr_hi,spl"]
    lines += [f"{r},50,{round(sr * 50)},{sr:.4f},0,1,{spl}" for r, sr, spl in rows]
    (d / "eval_log.csv").write_text("\n".join(lines) + "\n")


def test_the_training_that_ships_is_the_best_final_greedy_snapshot(tmp_path):
    from navtuner_cli.pipelines.shipping import best_training

    _curve(tmp_path, "dqn_7d", [(0, 0.4, 0.3), (4000, 0.56, 0.5)])
    _curve(tmp_path, "dqn_7d_s1", [(0, 0.4, 0.3), (2000, 0.90, 0.8), (4000, 0.60, 0.4)])  # peak earlier
    _curve(tmp_path, "dqn_7d_s2", [(4000, 0.60, 0.45)])
    chosen, rows = best_training(tmp_path, ["dqn_7d", "dqn_7d_s1", "dqn_7d_s2"])
    assert chosen == "dqn_7d_s2"  # ties on the final SR go to the higher SPL, not the peak
    assert [r["rollout"] for r in rows] == [4000, 4000, 4000]
    _curve(tmp_path, "a", [(10, 0.5, 0.5)])
    _curve(tmp_path, "b", [(10, 0.5, 0.5)])
    assert best_training(tmp_path, ["a", "b"])[0] == "a"  # then the order given
    with pytest.raises(NavTunerError, match="no greedy learning curve for c"):
        best_training(tmp_path, ["a", "c"])


# ------------------------------------------------------------------ static searches


def test_the_static_searches_are_units_whose_presets_the_evaluation_runs(smoke):
    names = [u.name for u in smoke.units]
    static = [u for u in smoke.units if u.info.get("kind") == "static"]
    assert [u.name for u in static] == ["baselines/static_7d", "baselines/static_2d"]
    assert all(names.index(u.name) < names.index("evaluate/maze") for u in static)
    u7 = static[0]
    assert u7.episodes == 3 * 2 * 1  # trials x seeds x levels: an upper bound
    assert u7.costs[0].key == "static@20" and u7.costs[0].parallel
    assert u7.info["seeds"] == [20000, 20001]
    assert "static.name=static_7d" in u7.overrides and "obstacles=nonuniform" in u7.overrides
    assert {"static_7d", "static_2d"} <= set(smoke.evaluation["tuners"])


def _scale_with(monkeypatch, **baselines):
    real = study_plans.load_yaml

    def scale(path):
        data = real(path)
        data["baselines"] = baselines
        return data

    monkeypatch.setattr(study_plans, "load_yaml", scale)


def test_a_static_search_on_evaluation_seeds_is_refused(tmp_path, monkeypatch):
    _scale_with(monkeypatch, static={"s7": ["static.space=7d", "static.seed_start=300000"]})
    with pytest.raises(NavTunerError, match="overlap the baselines/s7 search seeds 300000"):
        R.plan("smoke", tmp_path / "s", [f"paths.runs_dir={tmp_path / 'runs'}"])


@pytest.mark.parametrize("name", ["fixed", "dqn_7d"])
def test_a_baseline_named_like_a_package_preset_is_refused(tmp_path, monkeypatch, name):
    _scale_with(monkeypatch, static={name: ["static.space=2d"]})
    with pytest.raises(NavTunerError, match=f"{name} is already a tuner preset"):
        R.plan("smoke", tmp_path / "s", [f"paths.runs_dir={tmp_path / 'runs'}"])


def test_a_bad_static_override_is_refused_before_any_unit(tmp_path, monkeypatch):
    _scale_with(monkeypatch, static={"s7": ["static.space=9d"]})
    with pytest.raises(NavTunerError, match="static.space"):
        R.plan("smoke", tmp_path / "s", [f"paths.runs_dir={tmp_path / 'runs'}"])


def test_the_static_unit_searches_and_writes_its_best_setting_as_a_fixed_preset(smoke):
    from navtuner_cli.config import load_spec
    from navtuner_cli.policy import static_best

    unit = next(u for u in smoke.units if u.name == "baselines/static_2d")
    line, measured = study_run._run_baselines(smoke, unit, True, "")
    (entry,) = static_best.read(smoke.out / "static_2d" / "static_best.json")["entries"]
    assert (entry["world"], entry["placement"], entry["fractions"]) == ("maze", "nonuniform", [1.0])
    assert entry["seeds"] == [20000, 20001] and set(entry["params"]) == {"max_depth", "planner_frequency"}
    assert line.startswith("static_2d: d_LA") and measured[0]["key"] == "static@20"
    assert 0 < measured[0]["amount"] <= 6
    text = (smoke.conf_dir / "tuner" / "static_2d.yaml").read_text()
    assert "static search (optuna TPE" in text and "seeds 20000-20001" in text
    ovs = [f"hydra.searchpath=['file://{smoke.conf_dir}']", "tuner=static_2d"]
    spec = load_spec(ovs)
    assert spec.tuner.kind == "fixed" and spec.tuner.name == "static_2d"
    assert {n: spec.tuner.params[n] for n in entry["params"]} == entry["params"]


def test_a_shipped_file_takes_the_commit_its_study_unit_ran_at():
    from navtuner_cli.pipelines.shipping import study_commit

    state = {"units": {"collect": {"commit": "c0"}, "dqn/dqn_7d": {"commit": "d7"},
                       "dqn/dqn_7d_s2": {"commit": "d72"}, "supervised/classifier_cnn": {"commit": "s"}}}  # fmt: skip
    assert study_commit(state, "dqn_7d_s2", "dqn") == "d72"  # its own unit, not a prefix match
    assert study_commit(state, "classifier_cnn", "classifier") == "s"
    assert study_commit(state, "oracle", "oracle") == "c0"  # best values come from the collection
    assert study_commit(state, "static_7d", "static") == ""  # no unit, and the units disagree
    same = {"units": {"a": {"commit": "x"}, "b": {"commit": "x"}}}
    assert study_commit(same, "static_7d", "static") == "x"
    assert study_commit(None, "dqn_7d", "dqn") == ""
