"""`navtuner tune-static`: a search writes a valid static_best.json, resumes after a
kill as the same study, and refuses bad static.* values with one line (exit 2)."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import optuna
import pandas as pd
import pytest
from typer.testing import CliRunner

HERE = Path(__file__).resolve().parent
if str(HERE) not in sys.path:
    sys.path.insert(0, str(HERE))

from static_episodes import landscape  # noqa: E402 (puts tests/experiment on the path)
from sweep_helpers import cli_cmd, ledger_count, worker_env  # noqa: E402

from navtuner_cli import params as P  # noqa: E402
from navtuner_cli.cli import app  # noqa: E402
from navtuner_cli.experiment.ledger import Ledger  # noqa: E402
from navtuner_cli.pipelines.static_search import run_static  # noqa: E402
from navtuner_cli.policy import static_best  # noqa: E402
from navtuner_cli.spec import EpisodeSpec  # noqa: E402


@pytest.fixture
def runs(tmp_path) -> Path:
    return tmp_path / "runs"


def _base(runs, fn="landscape", **static):
    settings = {"trials": 6, "batch": 3, "seeds": 8, **static}
    return [
        f"paths.runs_dir={runs}",
        f"static.episode_fn=static_episodes:{fn}",
        "executor.n_jobs=1",
        *(f"static.{k}={v}" for k, v in settings.items()),
    ]


def _trials(study_dir: Path, name: str):
    st = optuna.load_study(study_name=name, storage=f"sqlite:///{study_dir / 'optuna.sqlite'}")
    return st.get_trials(deepcopy=False)


def _by_hand(study_dir: Path) -> dict:
    """Per parameter setting: (successes, mean SPL, n) from the ledger records."""
    out: dict = {}
    with Ledger(study_dir, create=False) as led:
        for rec in led.records():
            params = rec["spec"]["tuner"]["params"]
            key = tuple(sorted(params.items()))
            ok, spl, n = out.get(key, (0, 0.0, 0))
            res = rec["result"]
            out[key] = (ok + (res["outcome"] == "success"), spl + res["spl"], n + 1)
    return {k: (ok, spl / n, n) for k, (ok, spl, n) in out.items()}


def test_tiny_search_writes_a_valid_file_with_the_best_trial(runs):
    report = run_static(_base(runs, seeds=8, seed_start=20000), quiet=True)
    root = runs / "static"
    table = static_best.read(root / "static_best.json")  # validates the format
    (entry,) = table["entries"]
    assert entry["study"] == "maze_f1" and entry["world"] == "maze"
    assert (entry["placement"], entry["rho"], entry["fractions"]) == ("uniform", 1.0, [1.0])
    assert entry["seeds"] == list(range(20000, 20008))
    assert entry["trials"] == entry["complete"] == 6
    assert set(entry["params"]) == set(P.SPACE_2D)
    trials = _trials(root / "maze_f1", "maze_f1")
    # Trial 0 is DV, the planner's values.
    assert trials[0].user_attrs["dv"] is True
    assert trials[0].params == {"max_depth": 4, "planner_frequency": 4}
    # Every trial's objective, recomputed by hand from its episodes in the ledger.
    hand = _by_hand(root / "maze_f1")
    scores = {}
    for t in trials:
        values = {n: P.bin_value(n, i) for n, i in t.params.items()}
        ok, spl, n = hand[tuple(sorted(values.items()))]
        assert n == 8
        assert t.user_attrs["sr"] == pytest.approx(ok / 8)
        assert t.value == pytest.approx(ok / 8 + spl / 9)
        scores[tuple(sorted(values.items()))] = (ok, spl)
    best = max(scores.values())
    ok, spl, _ = hand[tuple(sorted(entry["params"].items()))]
    assert (ok, spl) == best
    assert entry["objective"]["successes"] == ok and entry["objective"]["episodes"] == 8
    # Every trial's episodes are in the ledger: one record per distinct setting and seed.
    assert report.ran == sum(n for _, _, n in hand.values())
    csv = pd.read_csv(root / "static_trials.csv")
    assert len(csv) == 6 and set(csv["state"]) == {"complete"}
    assert (root / "static_search.png").stat().st_size > 0
    assert set(entry["importances"]) == set(P.SPACE_2D)

    # A rerun with more trials continues the same study; its trials' episodes are not rerun.
    first = [(t.number, t.params) for t in trials]
    report = run_static(_base(runs, trials=8, seed_start=20000), quiet=True)
    trials = _trials(root / "maze_f1", "maze_f1")
    assert [(t.number, t.params) for t in trials[:6]] == first
    assert [t.number for t in trials] == list(range(8))
    assert report.ran <= 2 * 8
    assert static_best.read(root / "static_best.json")["entries"][0]["trials"] == 8


def test_per_world_pools_levels_and_the_7d_space(runs):
    run_static(
        _base(runs, trials=2, batch=2, seeds=3, space="7d", per="world", levels="[0.5,1.0]"),
        quiet=True,
    )
    (entry,) = static_best.read(runs / "static" / "static_best.json")["entries"]
    assert entry["study"] == "maze" and entry["per"] == "world"
    assert entry["fractions"] == [0.5, 1.0] and entry["objective"]["episodes"] == 6
    assert set(entry["params"]) == set(P.NAMES)


def test_static_axes_run_every_trial_on_every_value_and_name_the_problems(runs):
    from navtuner_cli.config import compose
    from navtuner_cli.pipelines.static_search import most_episodes, static_settings

    ovs = _base(runs, trials=2, batch=2, seeds=2)
    report = run_static([*ovs, "static.axes={world.start_jitter: [0.0, 0.01, 0.02]}"], quiet=True)
    (entry,) = static_best.read(runs / "static" / "static_best.json")["entries"]
    assert entry["objective"]["episodes"] == 6  # 2 seeds x 3 axis values, per trial
    with Ledger(runs / "static" / "maze_f1", create=False) as led:
        jitters = {rec["spec"]["world"]["start_jitter"] for rec in led.records()}
    assert jitters == {0.0, 0.01, 0.02} and report.ran <= 2 * 6
    s = static_settings(compose(["static.axes={world.index: [1, 2, 3, 4]}", "static.seeds=5"]))
    assert most_episodes(s, [1.0]) == s["trials"] * 5 * 4
    # another set of problems under the same name is another study
    with pytest.raises(Exception, match="axes"):
        run_static([*ovs, "static.axes={world.start_jitter: [0.0, 0.03]}"], quiet=True)


def test_episode_errors_fail_their_trials(runs):
    report = run_static(_base(runs, fn="failing_landscape", trials=2, batch=2), quiet=True)
    assert report.errors > 0
    trials = _trials(runs / "static" / "maze_f1", "maze_f1")
    assert {t.state for t in trials} == {optuna.trial.TrialState.FAIL}
    assert not (runs / "static" / "static_best.json").exists()
    assert "no complete trial" in report.summary()


def test_a_search_whose_episodes_raised_exits_3(runs, capsys):
    code, out, err = _cli(["tune-static", "-q", *_base(runs, fn="failing_landscape", trials=2,
                                                        batch=2)])  # fmt: skip
    assert code == 3 and "episodes raised and failed their trials" in err
    code, _, err = _cli(["tune-static", "-q", *_base(runs, fn="landscape", trials=2, batch=2,
                                                     name="clean")])  # fmt: skip
    assert code == 0, err


def test_resume_after_kill_continues_the_same_study(runs):
    overrides = _base(runs, fn="slow_landscape", trials=6, batch=2, seeds=8)
    env = worker_env()  # sweep_episodes and the repository on the path; add static_episodes
    env["PYTHONPATH"] = os.pathsep.join((str(HERE), env["PYTHONPATH"]))
    proc = subprocess.Popen(
        cli_cmd("tune-static", "-q", *overrides),
        env=env,
        start_new_session=True,
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
    )
    study = runs / "static" / "maze_f1"
    deadline = time.monotonic() + 90
    try:  # past the first batch (16 episodes at most), inside the second
        while ledger_count(study / "ledger.sqlite") < 20 and time.monotonic() < deadline:
            assert proc.poll() is None, "the search ended before it could be killed"
            time.sleep(0.02)
    finally:
        os.killpg(proc.pid, signal.SIGKILL)
        proc.wait()
    before = ledger_count(study / "ledger.sqlite")
    assert before >= 20
    killed = _trials(study, "maze_f1")
    running = {t.number: t.params for t in killed if t.state == optuna.trial.TrialState.RUNNING}
    assert running, "the kill left no trial running"
    assert not (runs / "static" / "static_best.json").exists()

    report = run_static(overrides, quiet=True)
    trials = _trials(study, "maze_f1")
    assert [t.number for t in trials] == list(range(6))
    assert {t.state for t in trials} == {optuna.trial.TrialState.COMPLETE}
    # The trials left running were finished with their own settings, not replaced.
    assert {t.number: t.params for t in trials if t.number in running} == running
    # Only the episodes missing at the kill ran; none twice.
    with Ledger(study, create=False) as led:
        recs = list(led.records())
    assert len(recs) == before + report.ran == len({r["key"] for r in recs})
    for rec in recs[:5]:
        expected = landscape(EpisodeSpec.from_dict(rec["spec"])).outcome
        assert rec["result"]["outcome"] == expected
    assert static_best.read(runs / "static" / "static_best.json")["entries"][0]["trials"] == 6


# ------------------------------------------------------------------ command line


def _cli(argv, capsys=None) -> tuple[int, str, str]:
    r = CliRunner().invoke(app, argv)
    return r.exit_code, r.stdout, r.stderr


@pytest.mark.parametrize(
    ("override", "message"),
    [
        ("static.space=3d", "static.space must be one of"),
        ("static.trials=0", "static.trials must be an integer >= 1"),
        ("static.startup=0", "static.startup must be an integer >= 1 or null"),
        ("static.seeds=0", "static.seeds must be a count >= 1"),
        ("static.seeds=[1,1]", "static.seeds lists a seed twice"),
        ("static.per=scene", "static.per must be one of"),
        ("static.worlds=[atlantis]", "static.worlds: unknown world 'atlantis'"),
        ("static.levels=[1.5]", "static.levels must be a non-empty list of obstacle fractions"),
        ("static.timeout=0", "static.timeout must be > 0 or null"),
        ("static.episode_fn=nowhere:fn", "static.episode_fn 'nowhere:fn': cannot import"),
        ("tuner=oracle", "`navtuner tune-static` sets tuner itself"),
        ("obstacles.fraction=0.5", "sets obstacles.fraction itself"),
        ("world=campus", "sets world itself"),
    ],
)
def test_bad_static_values_exit_2_with_one_line(runs, capsys, override, message):
    code, out, err = _cli(["tune-static", "-q", *_base(runs), override], capsys)
    assert code == 2
    lines = err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("error: ") and message in lines[0], err
    assert "Traceback" not in err and out == ""
    assert not runs.exists()


def test_other_settings_under_the_same_name_are_refused_then_forced(runs, capsys):
    small = {"trials": 1, "batch": 1, "seeds": 2}
    code, out, err = _cli(["tune-static", "-q", *_base(runs, **small)], capsys)
    assert code == 0, err
    assert "maze_f1: best of 1 trials (trial 0): d_LA 3, f_GP 1" in out
    code, _, err = _cli(["tune-static", "-q", *_base(runs, **small, space="7d")], capsys)
    assert code == 2 and "was run with other settings (space, names)" in err
    assert static_best.read(runs / "static" / "static_best.json")["space"] == "2d"
    code, _, err = _cli(["tune-static", "-q", "--force", *_base(runs, **small, space="7d")], capsys)
    assert code == 0, err
    table = static_best.read(runs / "static" / "static_best.json")
    assert table["space"] == "7d" and table["entries"][0]["trials"] == 1


def test_startup_sets_the_random_trials_before_tpe_models():
    from navtuner_cli.config import compose
    from navtuner_cli.pipelines.static_search import _sampler, static_settings

    default = static_settings(compose(["static.trials=48"]))
    assert default["startup"] == 10  # min(10, trials // 3)
    assert static_settings(compose(["static.trials=6"]))["startup"] == 2
    wide = static_settings(compose(["static.trials=48", "static.startup=30"]))
    assert wide["startup"] == 30
    assert _sampler(wide, 0)._n_startup_trials == 30
