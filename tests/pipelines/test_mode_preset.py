"""A DQN's dominant setting, from its greedy episodes' parameter traces, as a preset."""

from __future__ import annotations

import pytest
from typer.testing import CliRunner

from analysis.modes import held_times, modes
from navtuner_cli import params as P
from navtuner_cli.cli import app
from navtuner_cli.errors import NavTunerError
from navtuner_cli.experiment.ledger import Ledger
from navtuner_cli.pipelines import mode_preset as M

A = {**{n: getattr(P.DEFAULTS, n) for n in P.NAMES}, "max_depth": 4.5, "planner_frequency": 0.25}
B = {**A, "selection_cost_hysteresis": 1.4, "feasibility_check_no_poses": 10}
DV = {n: getattr(P.DEFAULTS, n) for n in P.NAMES}


def _trace(*entries):
    return [{"t": t, **setting} for t, setting in entries]


def _key(setting):
    return tuple(float(setting[n]) for n in P.NAMES)


def test_each_entry_holds_until_the_next_and_the_last_until_the_end():
    held = held_times(_trace((0.0, A), (2.0, B), (4.0, A)), 7.0, P.NAMES)
    assert held == {_key(A): pytest.approx(5.0), _key(B): pytest.approx(2.0)}
    # An episode that ends at its last call holds that setting for no time.
    assert held_times(_trace((0.0, A), (2.0, B)), 2.0, P.NAMES)[_key(B)] == 0.0


def test_modes_are_ranked_by_time_held_over_all_episodes():
    results = [
        {"time": 7.0, "param_trace": _trace((0.0, A), (2.0, B), (4.0, A))},  # A 5, B 2
        {"time": 10.0, "param_trace": _trace((0.0, B))},  # B 10
        {"time": 3.0, "param_trace": _trace((0.0, DV))},  # DV 3
    ]
    ranked = modes(results, P.NAMES)
    assert [m.setting for m in ranked] == [_key(B), _key(A), _key(DV)]
    assert [m.seconds for m in ranked] == pytest.approx([12.0, 5.0, 3.0])
    assert [m.share for m in ranked] == pytest.approx([0.6, 0.25, 0.15])
    assert [m.episodes for m in ranked] == [2, 1, 1]


def _greedy_ledger(train_dir, rollouts, results):
    folder = train_dir / M.GREEDY_DIR / f"r{rollouts:06d}"
    folder.mkdir(parents=True)
    with Ledger(folder) as ledger:
        for i, r in enumerate(results):
            ledger.record(f"k{rollouts}-{i}", {}, {"seed": i}, r)
        ledger.record(f"k{rollouts}-err", {}, {"seed": 99}, error="boom")  # not counted


@pytest.fixture
def trained(tmp_path):
    train = tmp_path / "train_dqn_7d"
    _greedy_ledger(train, 100, [{"time": 50.0, "param_trace": _trace((0.0, A))}])
    _greedy_ledger(train, 200, [
        {"time": 6.0, "param_trace": _trace((0.0, A), (2.0, B))},  # A 2, B 4
        {"time": 8.0, "param_trace": _trace((0.0, B), (6.0, A))},  # B 6, A 2
    ])  # fmt: skip
    return train


def test_the_last_snapshot_gives_its_dominant_setting(trained):
    preset = M.derive(trained, "dqn_7d_mode")
    assert preset.rollouts == [200] and preset.episodes == 2
    assert preset.modes[0].share == pytest.approx(10 / 14)
    assert preset.params == {n: B[n] for n in P.NAMES}
    assert isinstance(preset.params["feasibility_check_no_poses"], int)
    # All snapshots: the first snapshot's 50 s of A outweigh B.
    every = M.derive(trained, "dqn_7d_mode", snapshots="all")
    assert every.rollouts == [100, 200] and every.params == {n: A[n] for n in P.NAMES}


def test_the_written_preset_composes_as_a_fixed_tuner_with_those_values(trained, tmp_path):
    from navtuner_cli.config import load_spec
    from navtuner_cli.tuners.base import TunerContext
    from navtuner_cli.tuners.fixed import FixedTuner

    conf = tmp_path / "conf" / "tuner"
    conf.mkdir(parents=True)
    M.write(M.derive(trained, "dqn_7d_mode"), conf / "dqn_7d_mode.yaml")
    text = (conf / "dqn_7d_mode.yaml").read_text()
    assert "71.4 % of the driven time" in text and str(trained) in text
    spec = load_spec([f"hydra.searchpath=[file://{tmp_path / 'conf'}]", "tuner=dqn_7d_mode"])
    assert spec.tuner.kind == "fixed" and spec.tuner.name == "dqn_7d_mode"
    import numpy as np

    ctx = TunerContext(spec=spec, world=None, params=P.DEFAULTS, rng=np.random.default_rng(0))
    held = FixedTuner(spec.tuner).reset(ctx)
    assert {n: getattr(held, n) for n in P.NAMES} == {n: B[n] for n in P.NAMES}


def test_no_greedy_snapshots_is_one_line(tmp_path):
    with pytest.raises(NavTunerError, match="no greedy snapshots evaluated"):
        M.derive(tmp_path, "x")


def test_command_lists_the_modes_and_writes_the_preset(trained, tmp_path):
    out = tmp_path / "p.yaml"
    r = CliRunner().invoke(app, ["mode-preset", str(trained), "--out", str(out)])
    assert r.exit_code == 0, r.output
    assert "dqn_7d_mode: 2 greedy episodes of rollouts 200" in r.stdout
    assert "71.4 % of the time, in 2 episodes" in r.stdout and out.is_file()
    bad = CliRunner().invoke(app, ["mode-preset", str(tmp_path / "nothing")])
    assert bad.exit_code == 2 and "no greedy snapshots evaluated" in bad.stderr
    assert len(bad.stderr.strip().splitlines()) == 1
