"""Batch collection: sample encoding, grid planning, best-value tie-break, dataset, labels.

The collection here runs through the real sweep engine with a crafted episode
function (`crafted_episode`, below) whose outcome, path length and time are a
table of (parameter, rho, bin, seed), so the best values are known by hand.
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

import numpy as np
import pytest

from navtuner_cli import params as P
from navtuner_cli.config import compose
from navtuner_cli.errors import NavTunerError
from navtuner_cli.experiment.result import EpisodeResult
from navtuner_cli.learn import dataset as D
from navtuner_cli.pipelines import collection as C

HERE = Path(__file__).resolve().parent
if str(HERE) not in sys.path:
    sys.path.insert(0, str(HERE))

EPISODE_FN = "test_collect:crafted_episode"

# (parameter, rho, value) -> per seed (outcome, path length [m], time [s]).
S, F = "success", "collision"
TABLE = {
    # rho 0.75: 1.5 and 3.0 both 100 %; 3.0 has the shorter mean path -> 3.0.
    ("max_depth", 0.75, 1.5): [(S, 10.0, 30.0), (S, 12.0, 30.0)],
    ("max_depth", 0.75, 3.0): [(S, 9.0, 50.0), (S, 11.0, 50.0)],
    ("max_depth", 0.75, 4.5): [(S, 5.0, 10.0), (F, 2.0, 3.0)],
    # rho 1.5: 3.0 and 4.5 tie on SR and path; 4.5 is faster -> 4.5.
    ("max_depth", 1.5, 1.5): [(S, 8.0, 10.0), (F, 1.0, 1.0)],
    ("max_depth", 1.5, 3.0): [(S, 10.0, 25.0), (S, 10.0, 25.0)],
    ("max_depth", 1.5, 4.5): [(S, 11.0, 20.0), (S, 9.0, 20.0)],
    # rho 0.75: SR beats path length -> 1.0.
    ("planner_frequency", 0.75, 0.25): [(S, 5.0, 10.0), (F, 1.0, 1.0)],
    ("planner_frequency", 0.75, 1.0): [(S, 20.0, 60.0), (S, 20.0, 60.0)],
    # rho 1.5: no success anywhere -> the smaller value, 0.25.
    ("planner_frequency", 1.5, 0.25): [(F, 3.0, 9.0), (F, 3.0, 9.0)],
    ("planner_frequency", 1.5, 1.0): [(F, 4.0, 2.0), (F, 4.0, 2.0)],
}
BINS = {"max_depth": [1.5, 3.0, 4.5], "planner_frequency": [0.25, 1.0]}


def _swept(spec) -> tuple[str, float]:
    ((name, value),) = spec.tuner.params.items()
    return name, float(value)


def crafted_samples(spec) -> list[dict]:
    """seed + 1 samples whose egocircle reads rho / 2 and scan reads rho [m]."""
    rho = spec.obstacles.rho
    name, value = _swept(spec)
    params = P.from_mapping({name: value})
    return [
        {
            "t": 2.0 * (k + 1),
            "egocircle": np.full(spec.planner.egocircle_bins, rho / 2),
            "scan": np.full(spec.sensor.rays, rho),
            "params": params,
            "pose": np.array([k, -k, 0.5]),
        }
        for k in range(spec.seed + 1)
    ]


def crafted_episode(spec) -> EpisodeResult:
    name, value = _swept(spec)
    outcome, length, t = TABLE[(name, spec.obstacles.rho, value)][spec.seed]
    result = EpisodeResult(
        outcome=outcome,
        path_length=length,
        time=t,
        l_min=length,
        spl=1.0 if outcome == S else 0.0,
        replans=0,
        wall_time=0.0,
        world=spec.world.name,
        seed=spec.seed,
        tuner=spec.tuner.name,
        start=[0.0, 0.0, 0.0],
        goal=[1.0, 1.0],
        obstacles_requested=spec.obstacles.count,
        obstacles_placed=spec.obstacles.count,
    )
    samples = crafted_samples(spec)
    result.extra["samples"] = D.encode_samples(
        samples, spec.planner.egocircle_bins, spec.sensor.rays
    )
    return result


def crafted_overrides(runs: Path) -> list[str]:
    return [
        f"paths.runs_dir={runs}",
        "collect.name=crafted",
        "collect.rhos=[0.75,1.5]",
        "collect.runs=2",
        "collect.bins.max_depth=[4.5,1.5,3.0]",
        "collect.bins.planner_frequency=[0.25,1.0]",
        f"collect.episode_fn={EPISODE_FN}",
        "executor.n_jobs=1",
    ]


@pytest.fixture(scope="module")
def crafted_run(tmp_path_factory):
    runs = tmp_path_factory.mktemp("collect") / "runs"
    report = C.run_collect(crafted_overrides(runs), quiet=True)
    return runs, report


# ------------------------------------------------------------------ samples


def test_samples_roundtrip_within_quantisation():
    rng = np.random.default_rng(3)
    ego = rng.uniform(0, 1, (3, 512))
    scan = rng.uniform(0.05, 5.5, (3, 128))
    scan[0, :4] = 6.5  # no return: range_max + 1
    scan[1, 7] = np.nan
    samples = [
        {
            "t": 2.0 * (i + 1),
            "egocircle": ego[i],
            "scan": scan[i],
            "params": P.DEFAULTS.replace(max_depth=1.5 + i),
            "pose": np.array([i, 2.0 * i, -0.5]),
        }
        for i in range(3)
    ]
    enc = D.encode_samples(samples, 512, 128)
    json.dumps(enc)  # a ledger record must hold it as JSON
    dec = D.decode_samples(json.loads(json.dumps(enc)))
    assert dec["ego"].shape == (3, 512) and dec["scan"].shape == (3, 128)
    assert np.max(np.abs(dec["ego"] - ego)) <= 0.5 / 255 + 1e-7
    ok = ~np.isnan(scan)
    assert np.max(np.abs(dec["scan"][ok] - scan[ok])) <= 0.0005 + 1e-6
    assert np.all(dec["scan"][0, :4] == np.float32(6.5))
    assert np.isnan(dec["scan"][1, 7]) and np.isnan(dec["scan"]).sum() == 1
    assert dec["t"].tolist() == [2.0, 4.0, 6.0]
    assert dec["params"][:, 0].tolist() == [1.5, 2.5, 3.5]
    assert dec["params"][2].tolist()[1:] == [
        float(v) for v in list(P.DEFAULTS.as_dict().values())[1:]
    ]
    assert dec["pose"][2].tolist() == [2.0, 4.0, -0.5]
    empty = D.decode_samples(D.encode_samples([], 512, 128))
    assert empty["ego"].shape == (0, 512)


def test_samples_refuse_wrong_sizes():
    s = {
        "t": 2.0,
        "egocircle": np.zeros(100),
        "scan": np.zeros(128),
        "params": P.DEFAULTS,
        "pose": np.zeros(3),
    }
    with pytest.raises(ValueError, match="100 bins"):
        D.encode_samples([s], 512, 128)


# ------------------------------------------------------------------ settings and grid


@pytest.mark.parametrize(
    "override, message",
    [
        ("collect.parameters=[max_depth,speed]", "unknown parameter 'speed'"),
        ("collect.parameters=[max_depth,max_depth]", "twice"),
        ("collect.parameters=[]", "empty"),
        ("collect.bins.max_depth=[1.2]", "not one of its bins"),
        ("collect.rhos=[0.75,-1.0]", "collect.rhos"),
        ("collect.runs=0", "collect.runs"),
        ("collect.timeout=0", "collect.timeout"),
        ("collect.name=a/b", "bad collect.name"),
    ],
)
def test_settings_refuse_bad_values(override, message):
    with pytest.raises(NavTunerError, match=message):
        C.collect_settings(compose(C.normalize_overrides([override])))


@pytest.mark.parametrize(
    "override",
    ["tuner=oracle", "tuner.params.max_depth=2.0", "sweep.seeds=3", "obstacles.rho=1.0", "seed=4"],
)
def test_owned_overrides_refused(tmp_path, override):
    with pytest.raises(NavTunerError, match="sets .* itself"):
        C.plan_collect([f"paths.runs_dir={tmp_path}", override], connect=False)


def test_owned_override_message(tmp_path):
    with pytest.raises(NavTunerError) as info:
        C.plan_collect([f"paths.runs_dir={tmp_path}", "obstacles.rho=1.0"], connect=False)
    assert str(info.value) == (
        "`navtuner collect` sets obstacles.rho itself (tuner=fixed, sweep grid, seeds, "
        "uniform obstacles): drop the override and use collect.* instead"
    )


def test_plan_builds_single_coordinate_grids_without_writing(tmp_path):
    runs = tmp_path / "runs"
    ovs = [
        f"paths.runs_dir={runs}",
        "collect.rhos=[1.5,0.75]",
        "collect.runs=3",
        "collect.seed_start=10",
        "collect.bins.max_depth=[3.0,1.0]",
        "collect.timeout=42",
    ]
    plan = C.plan_collect(ovs, connect=False)
    assert not runs.exists()
    assert plan.rhos == [0.75, 1.5]
    assert plan.bins == {
        "max_depth": [1.0, 3.0],
        "planner_frequency": list(P.BINS["planner_frequency"]),
    }
    assert [p for p, _ in plan.sweeps] == ["max_depth", "planner_frequency"]
    assert plan.n_episodes == 2 * 2 * 3 + 2 * 5 * 3
    for param, sweep in plan.sweeps:
        assert sweep.run_dir == runs / "collect" / param
        seen = set()
        for cell in sweep.cells:
            spec = cell.spec
            assert spec.tuner.kind == "fixed" and set(spec.tuner.params) == {param}
            assert spec.obstacles.count == 200 and spec.obstacles.placement == "uniform"
            assert spec.world.name == "maze" and spec.world.layout == 0
            assert spec.episode.timeout == 42.0
            assert spec.seed in (10, 11, 12)
            seen.add((spec.obstacles.rho, spec.tuner.params[param], spec.seed))
        assert len(seen) == len(sweep.cells)
        assert {v for _, v, _ in seen} == set(plan.bins[param])


# ------------------------------------------------------------------ best values and dataset


def test_best_values_tie_break(crafted_run):
    runs, report = crafted_run
    table = json.loads((runs / "crafted" / "best_values.json").read_text())
    assert table["rhos"] == [0.75, 1.5]
    assert table["parameters"]["max_depth"]["best"] == [3.0, 4.5]
    assert table["parameters"]["planner_frequency"]["best"] == [1.0, 0.25]
    cands = {(c["rho"], c["value"]): c for c in table["parameters"]["max_depth"]["candidates"]}
    assert cands[(0.75, 4.5)]["sr"] == 0.5 and cands[(0.75, 4.5)]["path_length"] == 5.0
    assert cands[(1.5, 3.0)]["time"] == 25.0 and cands[(1.5, 3.0)]["n"] == 2
    assert report.table == table
    assert (runs / "crafted" / "best_values.png").stat().st_size > 1000
    assert "best values at rho 0.75 m: d_LA 3, f_GP 1" in report.summary()
    assert "warning: no f_GP bin succeeded at rho 1.5 m" in report.summary()
    assert "no d_LA bin" not in report.summary()


def test_dataset_rows_match_episodes(crafted_run):
    runs, report = crafted_run
    ds = D.load(runs / "crafted")
    # seed 0 gives 1 sample, seed 1 gives 2: 3 per cell, 2 rho x (3 + 2) bins.
    assert len(ds) == report.n_samples == 3 * 2 * 5
    assert ds.X_ego.shape == (30, 512) and ds.X_scan.shape == (30, 128)
    assert np.allclose(ds.X_ego, ds.rho[:, None] / 2, atol=0.5 / 255)
    assert np.allclose(ds.X_scan, ds.rho[:, None], atol=1e-3)
    swept = np.array([P.NAMES.index(str(s)) for s in ds.swept])
    assert np.array_equal(ds.params[np.arange(len(ds)), swept], ds.swept_value)
    for name in BINS:
        m = ds.swept == name
        assert m.sum() == 3 * 2 * len(BINS[name])
        assert sorted(set(ds.swept_value[m].tolist())) == BINS[name]
    assert len(set(ds.episode.tolist())) == 20
    assert set(ds.outcome.tolist()) == {"success", "collision"}


def test_rerun_resumes_and_rewrites_the_same_outputs(crafted_run):
    runs, first = crafted_run
    before = (runs / "crafted" / "best_values.json").read_text()
    report = C.run_collect(crafted_overrides(runs), quiet=True)
    assert all(r.ran == 0 and r.skipped == r.total for _, r in report.sweeps)
    assert (runs / "crafted" / "best_values.json").read_text() == before
    assert report.n_samples == first.n_samples


def test_labels_and_inputs_match_the_tuner(crafted_run, tmp_path):
    """Training inputs are exactly what SupervisedTuner builds from the same observation."""
    from navtuner_cli.learn.supervised import train_supervised
    from navtuner_cli.spec import EpisodeSpec, TunerSpec
    from navtuner_cli.tuners.base import Observation, TunerContext
    from navtuner_cli.tuners.learned import SupervisedTuner

    runs, _ = crafted_run
    ds = D.load(runs / "crafted")
    table = json.loads((runs / "crafted" / "best_values.json").read_text())
    names = P.SPACE_2D
    for observation in ("egocircle", "scan"):
        X, y = D.training_arrays(ds, table, names, observation)
        expect_y = np.where(ds.rho[:, None] == 0.75, [[3.0, 1.0]], [[4.5, 0.25]])
        assert np.array_equal(y, expect_y)
        model, _ = train_supervised(X, y, names, "linear", "classifier", epochs=1, val_fraction=0)
        path = model.save(tmp_path / observation / "model.pt", space="2d", observation=observation)
        spec = TunerSpec(
            name="t", kind="classifier", arch="linear", model=str(path), observation=observation
        )
        tuner = SupervisedTuner(spec)
        ep = EpisodeSpec()
        tuner.reset(
            TunerContext(spec=ep, world=None, params=P.DEFAULTS, rng=np.random.default_rng(0))
        )
        for i in range(0, len(ds), 7):
            obs = Observation(
                t=2.0,
                pose=np.zeros(3),
                egocircle=ds.X_ego[i],
                scan=ds.X_scan[i],
                params=P.Params(**dict(zip(P.NAMES, ds.params[i].tolist(), strict=True))),
            )
            assert np.array_equal(tuner.inputs(obs), X[i])


def test_labels_refuse_missing_curves_and_unknown_rho():
    table = {"rhos": [0.75, 1.5], "parameters": {"max_depth": {"best": [1.5, 4.0]}}}
    with pytest.raises(NavTunerError, match="no best values of planner_frequency"):
        D.labels(np.array([0.75]), table, P.SPACE_2D)
    with pytest.raises(NavTunerError, match=r"rho \[1.0\]"):
        D.labels(np.array([0.75, 1.0]), table, ("max_depth",))
    assert D.labels(np.array([1.5, 0.75]), table, ("max_depth",)).tolist() == [[4.0], [1.5]]


def test_export_refuses_records_without_samples(tmp_path):
    from navtuner_cli.experiment.ledger import Ledger

    run = tmp_path / "c"
    (run / "max_depth").mkdir(parents=True)
    with Ledger(run / "max_depth") as ledger:
        ledger.record(
            "k1",
            axes={"tuner.params.max_depth": 1.5},
            spec={"seed": 0},
            result={"outcome": "success", "extra": {}},
        )
    with pytest.raises(NavTunerError, match="no recorded samples"):
        D.export(run, ["max_depth"])
    assert not (run / "dataset.npz").exists()
    with pytest.raises(NavTunerError, match="no collect ledger for planner_frequency"):
        D.export(run, ["planner_frequency"])
