"""`navtuner reproduce`: the plan of each scale, refused inputs, stage skipping and
resume (with stand-in stages), the real collect stage of the smoke scale alone, and,
under -m slow, the smoke scale end to end."""

from __future__ import annotations

import json
import sys
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).resolve().parent))

from test_sweep_cli import _run  # noqa: E402

from navtuner_cli.errors import NavTunerError  # noqa: E402
from navtuner_cli.pipelines import study as R  # noqa: E402
from navtuner_cli.pipelines.study import plans as study_plan  # noqa: E402
from navtuner_cli.pipelines.study import rates as study_rates  # noqa: E402
from navtuner_cli.pipelines.study import runner as study_run  # noqa: E402
from navtuner_cli.vocab import SUPERVISED_PRESETS  # noqa: E402

PAPER_TUNERS = {
    "fixed", "oracle", "classifier_linear", "classifier_mlp", "classifier_cnn",
    "regressor_linear", "regressor_mlp", "regressor_cnn",
    "dqn_2d_scratch", "dqn_2d_warm", "dqn_7d", "dqn_2d_long",
    "dqn_7d_s1", "dqn_7d_s2", "dqn_2d_long_s1", "dqn_2d_long_s2",  # more training seeds
    "static_7d", "static_2d",  # the best settings of the baselines stage's static searches
    "dqn_7d_mode", "dqn_7d_s1_mode", "dqn_7d_s2_mode",  # derived by the baselines stage
}  # fmt: skip


def _plan_json(capsys, tmp_path, scale, *extra):
    out = tmp_path / "study"
    before = sorted(tmp_path.rglob("*"))
    code, text, err = _run(["reproduce", "--scale", scale, "--out", str(out), "--plan", "--json",
                            f"paths.runs_dir={tmp_path / 'runs'}", *extra], capsys)  # fmt: skip
    assert code == 0, err
    assert not out.exists() and sorted(tmp_path.rglob("*")) == before  # --plan writes nothing
    return json.loads(text)


@pytest.fixture(scope="module")
def plans(tmp_path_factory):
    """The projection of every scale, as --plan --json prints it (planned once)."""
    root = tmp_path_factory.mktemp("plans")
    runs = root / "runs"
    out = {}
    for scale in R.SCALES:
        study = R.plan(scale, root / scale, [f"paths.runs_dir={runs}"])
        out[scale] = json.loads(json.dumps(R.projection(study)))
    assert not runs.exists() and not any((root / s).exists() for s in R.SCALES)
    return out


def test_plan_json_from_the_command_line_writes_nothing(tmp_path, capsys, plans):
    p = _plan_json(capsys, tmp_path, "paper")
    assert {k: v for k, v in p.items() if k != "out"} == {
        k: v for k, v in plans["paper"].items() if k != "out"
    }


def test_paper_plan_has_the_papers_counts(plans):
    p = plans["paper"]
    assert set(p) >= {"scale", "stages", "evaluation", "projected_s", "projected_s_per_workers"}
    stages = {s["name"]: s for s in p["stages"]}
    assert list(stages) == ["collect", "supervised", "dqn", "baselines", "evaluate", "report"]
    # The static searches (7D, 2D) and the mode of each dqn_7d training.
    assert stages["baselines"]["units"] == 5
    assert stages["baselines"]["episodes"] == (150 + 50) * 40  # trials x seeds, at most
    assert stages["collect"]["episodes"] == 3000
    assert stages["supervised"]["units"] == 6
    # The headline DQNs (7D, and the 2D at the 7D's budget) on three training seeds each.
    assert stages["dqn"]["rollouts"] == 1000 + 1000 + 3 * 4000 + 3 * 4000
    ev = p["evaluation"]
    assert set(ev["tuners"]) == PAPER_TUNERS
    assert ev["levels"] == [0.0, 0.25, 0.5, 0.75, 1.0]
    assert ev["seeds"]["maze"] >= 200 and ev["seeds"]["maze_layout1"] >= 200
    assert all(ev["seeds"][w] >= 50 for w in ("campus", "sector", "office"))
    n_eval = sum(ev["seeds"].values()) * len(ev["levels"]) * len(ev["tuners"])
    assert stages["evaluate"]["episodes"] == n_eval
    for s in p["stages"]:
        assert set(s) >= {"name", "episodes", "rollouts", "projected_s"} and s["projected_s"] > 0
    assert p["projected_s"] == pytest.approx(sum(s["projected_s"] for s in p["stages"]), abs=1)
    per = {int(k): v for k, v in p["projected_s_per_workers"].items()}
    assert sorted(per) == [4, 8, 16, 32]
    assert per[4] > per[8] > per[16] > per[32] > 0  # episodes spread, trainings do not


def test_each_scale_is_smaller_than_the_next(plans):
    totals = [sum(s["episodes"] for s in plans[x]["stages"]) for x in R.SCALES]
    assert totals[0] < totals[1] < totals[2]
    assert all(set(plans[x]["evaluation"]["tuners"]) == PAPER_TUNERS for x in R.SCALES)


@pytest.mark.parametrize("scale", ["quick", "paper"])
def test_early_stopping_reaches_the_training_not_the_evaluated_episodes(tmp_path, scale):
    from navtuner_cli.config import compose, to_object

    runs = tmp_path / "runs"
    study = R.plan(scale, runs / scale, [f"paths.runs_dir={runs}"])
    sup = [u for u in study.units if u.stage == "supervised"]
    assert len(sup) == 6
    for u in sup:
        s = to_object(compose(study.stage_overrides(u))).tuner.supervised
        assert s.patience == 10
        # the projection keeps the upper bound: every epoch
        assert u.costs[0].amount == s.epochs * study.units[0].episodes
    # The evaluation composes the supervised tuners without the training overrides: their
    # episodes keep the keys they had before early stopping existed.
    for u in (u for u in study.units if u.stage == "evaluate"):
        for preset in SUPERVISED_PRESETS:
            cfg = compose([*study.stage_overrides(u), f"tuner={preset}"])
            assert to_object(cfg).tuner.supervised.patience is None


def test_a_supervised_unit_stopped_early_measures_its_rate_per_epoch_run(tmp_path, monkeypatch):
    from navtuner_cli.pipelines import supervised_training as st

    runs = tmp_path / "runs"
    study = R.plan("quick", runs / "quick", [f"paths.runs_dir={runs}"])
    unit = next(u for u in study.units if u.stage == "supervised")
    monkeypatch.setattr(st, "plan_training", lambda ovs: ["job"])
    monkeypatch.setattr(st, "run_job", lambda job, quiet: st.TrainResult(
        "line", epochs_run=5, epochs=20, best_epoch=3, stop={}))  # fmt: skip
    line, (m,) = study_run._run_supervised(study, unit, True, "cmd")
    assert line == "line" and m["amount"] == pytest.approx(unit.costs[0].amount / 4)


def test_extra_tuner_and_workers_reach_the_plan(tmp_path, capsys):
    code, _, err = _run(["reproduce", "--plan", "--tuner", "static", "--out", str(tmp_path / "s"),
                         f"paths.runs_dir={tmp_path / 'runs'}"], capsys)  # fmt: skip
    assert code == 2 and "no static_best.json under" in err
    search = tmp_path / "runs" / "search"
    search.mkdir(parents=True)
    (search / "static_best.json").write_text("{}")
    p = _plan_json(capsys, tmp_path, "smoke", "--tuner", "static", "--workers", "3,5")
    assert p["evaluation"]["tuners"][-1] == "static"
    assert set(p["projected_s_per_workers"]) == {"3", "5"}
    study = R.plan("smoke", tmp_path / "s", [f"paths.runs_dir={tmp_path / 'runs'}"], ["static"])
    assert study.inputs == {"inputs/static/static_best.json": str(search / "static_best.json")}
    study_run._copy_inputs(study)  # what a run does first: the study keeps the file it evaluates
    assert (tmp_path / "s" / "inputs" / "static" / "static_best.json").read_text() == "{}"


def test_text_plan_names_every_stage(tmp_path, capsys):
    code, out, err = _run(
        ["reproduce", "--scale", "quick", "--plan", "--out", str(tmp_path / "q")], capsys
    )
    assert code == 0, err
    for stage in R.STAGES:
        assert f"  {stage}" in out
    assert "dask workers" in out and "paired seeds per cell" in out


@pytest.mark.parametrize(
    "argv, message",
    [
        (["--json"], "--json goes with --plan"),
        (["--plan", "executor.n_jobs=-1"], "executor.n_jobs"),
        (["--plan", "tuner=fixed"], "reproduce sets tuner itself"),
        (["--plan", "sweep.seeds=3"], "reproduce sets sweep.seeds itself"),
        (["--plan", "seed=1"], "reproduce sets seed itself"),
        (["--plan", "world.layout=1"], "reproduce sets world.layout itself"),
        (["--plan", "obstacles.rho=0.75"], "reproduce sets obstacles.rho itself"),
        (["--plan", "--tuner", "dqn"], "tuner dqn (dqn) is not one the study trains"),
        (["--plan", "--workers", "0"], "--workers takes positive integers"),
        (["--plan", "--tuner", "nosuchtuner"], "nosuchtuner"),
    ],
)
def test_refused_inputs_exit_2_with_one_line(argv, message, tmp_path, capsys):
    out = tmp_path / "study"
    code, _, err = _run(["reproduce", "--out", str(out), *argv], capsys)
    assert code == 2
    lines = err.strip().splitlines()
    assert len(lines) == 1 and message in lines[0], err
    assert not out.exists()


def test_the_scale_is_a_choice_listed_in_help_and_checked_before_anything(tmp_path, capsys):
    code, out, _ = _run(["reproduce", "--help"], capsys)
    assert code == 0 and "|".join(R.SCALES) in out
    study = tmp_path / "study"
    code, out, err = _run(["reproduce", "--scale", "huge", "--out", str(study), "--plan"], capsys)
    assert code == 2 and out == "" and not study.exists()
    assert "'huge' is not one of 'smoke', 'quick', 'paper'" in " ".join(err.replace("│", " ").split())


def test_a_folder_of_another_scale_or_not_a_study_is_refused(tmp_path, capsys):
    out = tmp_path / "study"
    out.mkdir()
    (out / R.STATE_FILE).write_text(json.dumps({"scale": "quick", "overrides": [], "units": {}}))
    code, _, err = _run(["reproduce", "--scale", "smoke", "--out", str(out)], capsys)
    assert code == 2 and "holds a quick study" in err
    other = tmp_path / "other"
    other.mkdir()
    (other / "notes.txt").write_text("mine")
    code, _, err = _run(["reproduce", "--scale", "smoke", "--out", str(other)], capsys)
    assert code == 2 and "not a study folder" in err
    (out / R.STATE_FILE).write_text("{trunc")
    code, _, err = _run(["reproduce", "--scale", "quick", "--out", str(out)], capsys)
    assert code == 2 and "damaged" in err and len(err.strip().splitlines()) == 1


def test_evaluation_seeds_overlapping_a_collection_are_refused(tmp_path):
    study = R.plan("smoke", tmp_path / "s")
    from navtuner_cli.config import compose

    collect = {"seed_start": 299999, "runs": 2}
    with pytest.raises(NavTunerError, match="overlap the collection seeds"):
        study_plan._check_seed_ranges(300000, 1, collect, study.units, compose([]))
    with pytest.raises(NavTunerError, match="overlap the DQN training seeds"):
        study_plan._check_seed_ranges(2**30 - 1, 5, {"seed_start": 0, "runs": 1}, study.units, compose([]))
    study_plan._check_seed_ranges(300000, 1, {"seed_start": 0, "runs": 50}, study.units, compose([]))


def test_measured_rates_replace_the_reference_and_scale_with_workers(tmp_path):
    runs = tmp_path / "runs"
    study = R.plan("paper", runs / "paper", [f"paths.runs_dir={runs}"])
    before = R.projection(study, (1, 2))
    assert all(v["source"].startswith("reference") for v in before["rates"].values())
    old = runs / "reproduce_quick"
    old.mkdir(parents=True)
    # 100 maze evaluation episodes took 50 s on 2 workers: 1 worker-second each.
    m = {"key": "evaluate:maze@300", "amount": 100, "wall_s": 50.0, "workers": 2, "cpu_s": 100.0}
    (old / R.STATE_FILE).write_text(
        json.dumps({"scale": "quick", "units": {"evaluate/maze": {"measured": [m]}}})
    )
    after = R.projection(study, (1, 2))
    rate = after["rates"]["evaluate:maze@300"]
    assert rate["s_per_unit"] == pytest.approx(1.0) and rate["source"].endswith(R.STATE_FILE)
    maze_eps = sum(u.episodes for u in study.units if u.info.get("world") == "maze")
    one, two = after["projected_s_per_workers"]["1"], after["projected_s_per_workers"]["2"]
    # Episodes split over workers; the maze's share halves from 1 to 2 workers.
    ref = study_rates.rates(runs)
    others = sum(
        ref[c.key]["rate"] * c.amount
        for u in study.units for c in u.costs if c.parallel and c.key != "evaluate:maze@300"
    )  # fmt: skip
    assert one - two == pytest.approx((maze_eps * 1.0 + others) / 2, rel=1e-3)


def test_a_rate_scaled_from_another_time_limit_is_shown_as_used(tmp_path, monkeypatch):
    runs = tmp_path / "runs"
    study = R.plan("paper", runs / "paper", [f"paths.runs_dir={runs}"])
    table = study_rates.rates(runs)
    # Only a rate at half the time limit: projected at twice its seconds per episode.
    del table["evaluate:maze@300"]
    table["evaluate:maze@150"] = {"rate": 0.25, "amount": 0.0, "source": "reference"}
    monkeypatch.setattr(study_rates, "rates", lambda runs: table)
    rate = R.projection(study, (1,))["rates"]["evaluate:maze@300"]
    assert rate["s_per_unit"] == pytest.approx(0.5)
    assert rate["source"] == "reference (scaled from evaluate:maze@150)"


def _stand_ins(monkeypatch, calls, fail_at=None):
    def make(stage):
        def runner(study, unit, quiet, command, note=None):
            if unit.name == fail_at:
                raise KeyboardInterrupt
            calls.append(unit.name)
            # What later units (and a rerun) look for: the samples and the report.
            made = {"collect": f"{unit.info.get('name')}/dataset.npz", "report": "report/index.md"}
            if stage in made:
                (study.out / made[stage]).parent.mkdir(parents=True, exist_ok=True)
                (study.out / made[stage]).write_text("")
            return f"ran {unit.name}", [study_run._measure(f"{stage}:x", 2, 1.0, 1)]

        return runner

    monkeypatch.setattr(study_run, "_RUNNERS", {s: make(s) for s in R.STAGES})


def test_units_run_once_and_an_interrupted_study_resumes_at_the_unit(tmp_path, monkeypatch):
    study = R.plan("smoke", tmp_path / "s")
    names = [u.name for u in study.units]
    calls: list[str] = []
    _stand_ins(monkeypatch, calls, fail_at="dqn/dqn_7d")
    with pytest.raises(KeyboardInterrupt):
        R.run(study, say=lambda s: None)
    stop = names.index("dqn/dqn_7d")
    assert calls == names[:stop]
    state = json.loads((study.out / R.STATE_FILE).read_text())
    assert set(state["units"]) == set(names[:stop]) and state["scale"] == "smoke"
    calls.clear()
    _stand_ins(monkeypatch, calls)
    results = R.run(study, say=lambda s: None)
    assert calls == names[stop:]
    assert [r.skipped for r in results] == [n in names[:stop] for n in names]
    calls.clear()
    results = R.run(study, say=lambda s: None)
    assert calls == [] and all(r.skipped for r in results)  # nothing new: not even the report


def test_only_runs_the_named_units_once_their_inputs_are_done(tmp_path, monkeypatch):
    study = R.plan("smoke", tmp_path / "s")
    names = [u.name for u in study.units]
    calls: list[str] = []
    _stand_ins(monkeypatch, calls)
    # dqn/dqn_7d reads the collection (best values): refused until collect is done or named.
    with pytest.raises(NavTunerError, match=r"--only dqn/dqn_7d needs collect of the study"):
        R.select(study, ["dqn/dqn_7d"], R.check_resumable(study))
    R.run(R.select(study, ["collect", "dqn/dqn_7d"]), say=lambda s: None)
    assert calls == ["collect", "dqn/dqn_7d"]
    state = json.loads((study.out / R.STATE_FILE).read_text())
    assert set(state["units"]) == {"collect", "dqn/dqn_7d"}
    # A stage name picks all its units; collect is done now, so dqn alone is allowed.
    calls.clear()
    R.run(R.select(study, ["dqn"], R.check_resumable(study)), say=lambda s: None)
    assert calls == [n for n in names if n.startswith("dqn/") and n != "dqn/dqn_7d"]
    # The evaluation needs the supervised trainings, not done yet.
    with pytest.raises(NavTunerError, match=r"needs supervised/classifier_linear.*name it too"):
        R.select(study, ["evaluate"], R.check_resumable(study))
    with pytest.raises(NavTunerError, match="no such unit or stage"):
        R.select(study, ["dqn/nosuch"])
    # The whole study then runs what is left, and nothing twice.
    calls.clear()
    R.run(study, say=lambda s: None)
    assert calls == [n for n in names if n != "collect" and not n.startswith("dqn/")]


def test_only_from_the_command_line(tmp_path, capsys):
    p = _plan_json(capsys, tmp_path, "paper", "--only", "collect,dqn/dqn_7d")
    stages = {s["name"]: s for s in p["stages"]}
    assert list(stages) == ["collect", "dqn"]
    assert stages["dqn"]["rollouts"] == 4000
    code, _, err = _run(["reproduce", "--scale", "smoke", "--out", str(tmp_path / "s"),
                         "--only", "supervised"], capsys)  # fmt: skip
    lines = err.strip().splitlines()
    assert code == 2 and len(lines) == 1 and "needs collect" in lines[0], err
    assert not (tmp_path / "s").exists()


def test_a_study_resumed_with_other_tuners_is_refused(tmp_path, monkeypatch):
    runs = tmp_path / "runs"
    (runs / "search").mkdir(parents=True)
    (runs / "search" / "static_best.json").write_text("{}")
    ovs = [f"paths.runs_dir={runs}"]
    study = R.plan("smoke", tmp_path / "s", ovs)
    calls: list[str] = []
    _stand_ins(monkeypatch, calls, fail_at="report")
    with pytest.raises(KeyboardInterrupt):
        R.run(study, say=lambda s: None)
    with pytest.raises(NavTunerError, match=r"evaluates the tuners .*use the same --tuner"):
        R.run(R.plan("smoke", tmp_path / "s", ovs, ["static"]), say=lambda s: None)


def test_failed_episodes_leave_the_unit_unfinished_and_run_again(tmp_path, monkeypatch):
    from types import SimpleNamespace

    from navtuner_cli.experiment import sweep

    study = R.plan("smoke", tmp_path / "s")
    unit = next(u for u in study.units if u.stage == "evaluate")
    seen = []

    def plan_sweep(overrides, **kw):
        seen.append(kw.get("retry_errors"))
        return SimpleNamespace(todo=[1, 2])

    monkeypatch.setattr(sweep, "plan_sweep", plan_sweep)
    monkeypatch.setattr(sweep, "execute", lambda p, **kw: SimpleNamespace(errors=1, run_dir="d"))
    with pytest.raises(NavTunerError, match="1 episodes of evaluate/.* the failed ones run again"):
        study_run._run_evaluate(study, unit, True, "cmd")
    assert seen == [True]  # the rerun retries what raised


def test_the_study_keeps_its_id_and_turns_shipped_files_off(tmp_path, monkeypatch):
    study = R.plan("smoke", tmp_path / "s")
    assert study.id.startswith("smoke-") and len(study.id) == len("smoke-") + 12
    unit = next(u for u in study.units if u.stage == "evaluate")
    ovs = study.stage_overrides(unit)
    assert "paths.shipped=false" in ovs and f"paths.study={study.id}" in ovs
    _stand_ins(monkeypatch, [], fail_at="collect")
    with pytest.raises(KeyboardInterrupt):
        R.run(study, say=lambda s: None)
    assert json.loads((study.out / R.STATE_FILE).read_text())["id"] == study.id
    assert R.plan("smoke", tmp_path / "s").id == study.id  # a rerun is the same study
    assert R.plan("smoke", tmp_path / "t").id != study.id


def test_inside_the_study_only_its_own_models_are_used(tmp_path, monkeypatch):
    sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tuners"))
    from tuner_helpers import save_dqn

    from navtuner_cli.config import load_runnable_spec
    from navtuner_cli.policy import checkpoint, shipped

    # a shipped dqn_7d model, which outside the study any empty runs folder would use
    root = tmp_path / "shipped"
    root.mkdir()
    monkeypatch.setattr(shipped, "ROOT", root)
    save_dqn(tmp_path / "t" / "model.pt", space="7d")
    shipped.add(tmp_path / "t" / "model.pt", preset="dqn_7d", kind="dqn", trained_by="x",
                seeds=[0], commit="c")  # fmt: skip
    assert load_runnable_spec(["tuner=dqn_7d", f"paths.runs_dir={tmp_path / 'empty'}"]).tuner.model
    study = R.plan("smoke", tmp_path / "s")
    unit = next(u for u in study.units if u.stage == "evaluate")
    ovs = [*study.stage_overrides(unit), "tuner=dqn_7d"]
    with pytest.raises(NavTunerError, match="shipped models are off here"):
        load_runnable_spec(ovs)
    # a model another study trained, found under this study's folder
    path = study.out / "train_dqn_7d" / "models" / "dqn_7d" / "model.pt"
    state, meta = checkpoint.load(tmp_path / "t" / "model.pt")
    checkpoint.save(path, state, {**meta, "study": "smoke-0123456789ab"})
    with pytest.raises(NavTunerError, match=r"trained by another study \(id smoke-0123456789ab\)"):
        load_runnable_spec(ovs)
    checkpoint.save(path, state, {**meta, "study": study.id})
    assert load_runnable_spec(ovs).tuner.model == str(path.resolve())
    # what the study trains records its id (and the training seed)
    from navtuner_cli.pipelines.dqn_training import Trainer, prepare

    dqn = next(u for u in study.units if u.name == "dqn/dqn_7d")
    setup = prepare(study.stage_overrides(dqn))
    assert setup.study == study.id
    trainer = Trainer(setup)
    try:
        assert trainer._meta()["study"] == study.id and "seed" in trainer._meta()
    finally:
        trainer.close()


@pytest.mark.slow
def test_smoke_scale_end_to_end(tmp_path, capsys):
    out, kept = tmp_path / "study", tmp_path / "archive"
    argv = ["reproduce", "--scale", "smoke", "--out", str(out), "--archive", str(kept), "-q"]
    code, text, err = _run(argv, capsys)
    assert code == 0, err
    n = len(R.plan("smoke", out).units)
    assert n == 26 and f"{n} units run, 0 done before" in text
    state = json.loads((out / R.STATE_FILE).read_text())
    assert len(state["units"]) == n and all(u["done"] and u["commit"] for u in state["units"].values())
    col = out / "collect_smoke"
    assert (col / "dataset.npz").is_file() and (col / "best_values.json").is_file()
    for preset in SUPERVISED_PRESETS:
        assert (col / "models" / preset / "model.pt").is_file()
    for preset in ("dqn_2d_scratch", "dqn_2d_warm", "dqn_7d", "dqn_2d_long"):
        d = out / f"train_{preset}" / "models" / preset
        assert (d / "model.pt").is_file() and (d / "eval_log.csv").is_file()
    from navtuner_cli.experiment.ledger import Ledger

    n_tuners = len(PAPER_TUNERS)
    for scene in ("maze", "maze_layout1", "campus", "sector", "office"):
        with Ledger(out / f"eval_{scene}", create=False) as ledger:
            recs = list(ledger.records())
        assert len(recs) == 2 * n_tuners and all(r["status"] == "done" for r in recs)
        assert {r["spec"]["tuner"]["name"] for r in recs} == PAPER_TUNERS
        assert min(r["spec"]["seed"] for r in recs) >= 300000
    index = (out / "report" / "index.md").read_text()
    assert index.index("## Headline") < index.index("## Table I")
    for name in ("headline.csv", "table2_paired.csv", "paired_vs_dv.csv", "fig5_success_rate.png"):
        assert (out / "report" / name).is_file(), name
    code, text, err = _run(argv, capsys)
    assert code == 0 and f"0 units run, {n} done before" in text
    # The archive alone: no samples, buffers or ledgers, and a fresh folder goes on from it.
    assert not list(kept.rglob("dataset.npz")) and not list(kept.rglob("ledger.sqlite"))
    assert not list(kept.rglob("train_state.pt")) and not list(kept.rglob("snapshots"))
    assert (kept / "eval_maze" / "episodes.csv.gz").is_file() and (kept / "report" / "index.md").is_file()
    fresh = tmp_path / "fresh"
    code, text, err = _run([*argv[:4], str(fresh), *argv[5:]], capsys)
    assert code == 0, err
    assert f"1 units run, {n - 1} done before" in text  # the report, drawn from the tables
    assert json.loads((fresh / R.STATE_FILE).read_text())["id"] == state["id"]
    drawn = (fresh / "report" / "index.md").read_text()
    assert "## Headline" in drawn and "no config.yaml" not in drawn


def test_the_real_collect_stage_of_the_smoke_scale_end_to_end(tmp_path, capsys):
    """The cheap part of the slow test above, in the default suite: the first stage,
    real episodes and all, on its own (--only), its outputs, and its rerun skipped."""
    import numpy as np

    from navtuner_cli.experiment.ledger import Ledger
    from navtuner_cli.experiment.result import OUTCOMES

    out = tmp_path / "study"
    args = ["reproduce", "--scale", "smoke", "--only", "collect", "--out", str(out), "-q",
            "executor.n_jobs=1", f"paths.runs_dir={tmp_path / 'runs'}"]  # fmt: skip
    code, text, err = _run(args, capsys)
    assert code == 0, err
    assert "1 units run, 0 done before" in text, text
    state = json.loads((out / R.STATE_FILE).read_text())
    assert state["scale"] == "smoke" and list(state["units"]) == ["collect"]
    assert state["units"]["collect"]["done"]
    col = out / "collect_smoke"
    recs = []
    for param in ("max_depth", "planner_frequency"):  # one sweep per collected parameter
        with Ledger(col / param, create=False) as ledger:
            recs += list(ledger.records())
    assert len(recs) == 16 and all(r["status"] == "done" for r in recs)  # 2 runs x 2 rho x 4 bins
    for r in recs:  # real episodes: a real outcome of a 20 s episode at most
        res = r["result"]
        assert res["outcome"] in OUTCOMES and 0 < res["time"] <= 20.0 + 1e-6
        assert np.isfinite(res["l_min"]) and res["l_min"] > 0 and res["path_length"] >= 0
    best = json.loads((col / "best_values.json").read_text())
    assert best and (col / "dataset.npz").is_file()
    with np.load(col / "dataset.npz") as data:
        n = len(data["X_ego"])  # one sample per tuner decision of every episode
        assert int(data["episodes"]) == 16 and n >= 16
        assert data["X_ego"].shape == (n, 512) and data["params"].shape[0] == n
        assert set(np.unique(data["episode"])) == {r["key"] for r in recs}
    assert not (out / "report").exists() and not list(out.glob("eval_*"))  # only the stage asked
    code, text, err = _run(args, capsys)
    assert code == 0 and "0 units run, 1 done before" in text, text


def test_dv_finishes_the_smoke_evaluations_empty_problems(tmp_path):
    """The smoke scale can fail: DV (the fixed defaults) reaches the goal of each
    scene's first evaluation problem with no obstacles within the smoke's limit, so a
    broken navigation stack turns the smoke's numbers to 0 % and this test red."""
    from navtuner_cli.config import load_spec
    from navtuner_cli.experiment.episode import run_episode

    study = R.plan("smoke", tmp_path / "s")
    for unit in (u for u in study.units if u.stage == "evaluate"):
        ovs = [o for o in unit.overrides if not o.startswith("sweep.")]
        spec = load_spec([*ovs, "tuner=fixed", "obstacles.fraction=0.0",
                          f"seed={study.evaluation['seed_start']}"])  # fmt: skip
        result = run_episode(spec)
        assert result.outcome == "success", (unit.name, result.outcome, result.time)
        assert result.time < spec.episode.timeout
