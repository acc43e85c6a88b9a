"""`navtuner report` through the real entry point: files, exit codes, one-line errors."""

from __future__ import annotations

import importlib.util
from pathlib import Path

import pytest

from navtuner_cli import cli
from navtuner_cli.experiment.ledger import Ledger


def _factory():
    path = Path(__file__).resolve().parents[1] / "analysis" / "conftest.py"
    spec = importlib.util.spec_from_file_location("analysis_synthetic", path)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


synthetic = _factory()


def _run(argv, capsys):
    with pytest.raises(SystemExit) as exc:
        cli.main(argv)
    out = capsys.readouterr()
    return exc.value.code, out.out, out.err


def test_report_command_writes_files(tmp_path, capsys):
    run = synthetic.write_run(tmp_path / "eval", synthetic.eval_episodes(), synthetic.eval_errors())
    out = tmp_path / "rep"
    code, stdout, _ = _run(["report", str(run), "--out", str(out)], capsys)
    assert code == 0
    assert f"report: {out / 'index.html'} (73 episodes, 1 errors, 8 figures" in stdout
    assert "note: Table I" in stdout
    for stem in ("fig5_success_rate", "fig6_path_length", "fig7_time", "fig8_navtuner",
                 "difficulty_success", "paired_vs_dv", "paired_vs_best_fixed", "headline"):  # fmt: skip
        assert (out / f"{stem}.png").is_file() and not (out / f"{stem}.pdf").exists()
    assert (out / "index.md").is_file() and (out / "index.html").is_file()


def test_default_out_is_first_run_dir(tmp_path, capsys):
    a = synthetic.write_run(tmp_path / "a", synthetic.layout_episodes())
    b = synthetic.write_run(tmp_path / "b", synthetic.sweep_episodes())
    code, _, _ = _run(["report", str(a), str(b)], capsys)
    assert code == 0
    assert (a / "report" / "index.md").is_file() and not (b / "report").exists()
    assert (a / "report" / "table1_sensitivity.csv").is_file()  # the sweep came from b


@pytest.mark.parametrize("case", ["empty", "garbage", "missing", "format"])
def test_bad_input_is_one_line_exit_2(tmp_path, capsys, case):
    run = tmp_path / "run"
    argv = ["report", str(run)]
    if case == "empty":
        run.mkdir()
        Ledger(run).close()
    elif case == "garbage":
        run.mkdir()
        (run / "ledger.sqlite").write_text("not sqlite at all\n" * 50)
    elif case == "format":
        synthetic.write_run(run, synthetic.layout_episodes())
        argv += ["--format", "bmp"]
    code, _, err = _run(argv, capsys)
    assert code == 2
    lines = [ln for ln in err.splitlines() if ln.strip()]
    assert len(lines) == 1 and lines[0].startswith("error: ")
    assert "Traceback" not in err
    assert not (run / "report").exists()


def test_help_lists_options(capsys):
    code, stdout, _ = _run(["report", "--help"], capsys)
    assert code == 0
    assert "--out" in stdout and "--format" in stdout and "RUN_DIR" in stdout
