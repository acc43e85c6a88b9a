"""The SQLite ledger: atomic records, done never replaced, errors replaceable, bad files."""

from __future__ import annotations

import pytest

from navtuner_cli.errors import NavTunerError
from navtuner_cli.experiment.ledger import Ledger, decode_record


def test_done_wins_and_errors_are_replaced(tmp_path):
    with Ledger(tmp_path) as led:
        led.record("a", {"seed": 0}, {"seed": 0}, result={"outcome": "success"})
        led.record("a", {"seed": 0}, {"seed": 0}, error="Traceback ... late")
        led.record("b", {"seed": 1}, {"seed": 1}, error="Traceback ... first")
        led.record("b", {"seed": 1}, {"seed": 1}, error="Traceback ... second")
        assert led.keys("done") == {"a"} and led.keys("error") == {"b"}
        assert [r["error"] for r in led.records() if r["key"] == "b"] == ["Traceback ... second"]
        led.record("b", {"seed": 1}, {"seed": 1}, result={"outcome": "timeout"})
        assert led.keys("done") == {"a", "b"} and led.count() == 2
        recs = {r["key"]: r for r in led.records()}
        assert recs["a"]["result"] == {"outcome": "success"} and recs["a"]["error"] is None
        assert recs["b"]["result"] == {"outcome": "timeout"} and recs["b"]["error"] is None


def test_meta_and_numpy_values(tmp_path):
    import numpy as np

    with Ledger(tmp_path) as led:
        led.set_meta("config_hash", "abc")
        led.record("k", {}, {}, result={"x": np.float64(1.5), "v": np.arange(3)})
    with Ledger(tmp_path, create=False) as led:
        assert led.get_meta("config_hash") == "abc" and led.get_meta("nope", 7) == 7
        assert next(led.records())["result"] == {"x": 1.5, "v": [0, 1, 2]}


def test_decode_record_is_what_records_yields():
    row = ("k", "error", '{"seed": 1}', '{"seed": 1, "w": "maze"}', None, "Traceback", 2.5, "h")
    assert decode_record(row) == {
        "key": "k", "status": "error", "axes": {"seed": 1}, "spec": {"seed": 1, "w": "maze"},
        "result": None, "error": "Traceback", "finished_at": 2.5, "host": "h",
    }  # fmt: skip
    assert decode_record(("k", "done", "{}", "{}", '{"x": [1]}', None, 1.0, "h"))["result"] == {
        "x": [1]
    }


def test_missing_and_corrupt_ledgers_are_user_errors(tmp_path):
    with pytest.raises(NavTunerError, match="no ledger"):
        Ledger(tmp_path / "none.sqlite", create=False)
    bad = tmp_path / "ledger.sqlite"
    bad.write_bytes(b"this is not a database" * 100)
    with pytest.raises(NavTunerError, match="unreadable ledger"):
        Ledger(tmp_path, create=False)


def test_outcome_counts_skip_errors(tmp_path):
    with Ledger(tmp_path) as led:
        for i, outcome in enumerate(["success", "success", "collision", "timeout"]):
            led.record(f"k{i}", {}, {}, result={"outcome": outcome, "path": [[0, 1, 2]] * 50})
        led.record("e", {}, {}, error="Traceback")
        assert led.outcome_counts() == {"success": 2, "collision": 1, "timeout": 1}
