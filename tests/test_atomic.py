"""navtuner_cli.atomic: a file appears whole or not at all."""

from __future__ import annotations

import json
import os
import stat

import pytest

from navtuner_cli import atomic


def _mode(path) -> int:
    return stat.S_IMODE(os.stat(path).st_mode)


@pytest.fixture
def umask_022():
    old = os.umask(0o022)
    yield
    os.umask(old)


def test_the_file_appears_whole(tmp_path):
    path = tmp_path / "a.csv"
    with atomic.atomic_write(path, newline="") as fh:
        fh.write("x,y\r\n")
        assert not path.exists()  # nothing at the target until the block ends
        fh.write("1,2\r\n")
    assert path.read_bytes() == b"x,y\r\n1,2\r\n"
    assert [p.name for p in tmp_path.iterdir()] == ["a.csv"]


def test_helpers_write_text_bytes_and_json(tmp_path):
    assert atomic.write_text(tmp_path / "t.txt", "hé\n").read_text() == "hé\n"
    assert atomic.write_bytes(tmp_path / "b.bin", b"\x00\x01").read_bytes() == b"\x00\x01"
    written = atomic.write_json(tmp_path / "j.json", {"b": 1, "a": [2]}, indent=1, sort_keys=True)
    assert written.read_text() == json.dumps({"a": [2], "b": 1}, indent=1) + "\n"
    atomic.write_text(tmp_path / "t.txt", "again", fsync=True)
    assert (tmp_path / "t.txt").read_text() == "again"


@pytest.mark.parametrize("error", [RuntimeError, KeyboardInterrupt])
def test_a_failure_mid_write_keeps_the_old_file_and_leaves_no_temp(tmp_path, error):
    path = tmp_path / "state.json"
    path.write_text("old\n")
    with pytest.raises(error), atomic.atomic_write(path) as fh:
        fh.write("new, but only ha")
        raise error()
    assert path.read_text() == "old\n"
    assert [p.name for p in tmp_path.iterdir()] == ["state.json"]


@pytest.mark.parametrize("error", [RuntimeError, KeyboardInterrupt])
def test_a_failure_inside_atomic_path_keeps_the_old_file(tmp_path, error):
    path = tmp_path / "model.pt"
    path.write_bytes(b"old")
    with pytest.raises(error), atomic.atomic_path(path) as tmp:
        tmp.write_bytes(b"half")
        raise error()
    assert path.read_bytes() == b"old"
    assert [p.name for p in tmp_path.iterdir()] == ["model.pt"]


def test_the_mode_is_that_of_a_plain_open_or_the_one_asked(tmp_path, umask_022):
    assert _mode(atomic.write_text(tmp_path / "a.txt", "a")) == 0o644
    with atomic.atomic_path(tmp_path / "b.csv") as tmp:
        tmp.write_text("b")
    assert _mode(tmp_path / "b.csv") == 0o644
    os.umask(0o077)  # a stricter umask: perms still gives the files readers need
    assert _mode(atomic.write_text(tmp_path / "c.txt", "c", perms=0o644)) == 0o644
    assert _mode(atomic.write_text(tmp_path / "d.txt", "d")) == 0o600


def test_the_temporary_file_is_hidden_beside_the_target(tmp_path):
    path = tmp_path / "trials.csv"
    with atomic.atomic_write(path):
        (tmp,) = tmp_path.iterdir()
    assert tmp.name.startswith(".trials.csv.") and tmp.name.endswith(".tmp")
    assert not tmp.exists()


def test_atomic_path_keeps_the_suffix_writers_need(tmp_path):
    np = pytest.importorskip("numpy")
    fig_path = tmp_path / "curve.png"
    with atomic.atomic_path(fig_path) as tmp:
        assert tmp.parent == tmp_path and tmp.name.startswith(".curve.png.")
        assert tmp.suffix == ".png"  # matplotlib picks the format from it
        assert tmp.is_file()  # reserved, so no other writer takes the name
        tmp.write_bytes(b"png")
    assert fig_path.read_bytes() == b"png"

    # np.savez appends .npz to a name without it: the suffix argument prevents that
    out = tmp_path / "dataset.bin"
    with atomic.atomic_path(out, suffix=".npz") as tmp:
        assert tmp.suffix == ".npz"
        np.savez(tmp, a=np.arange(3))
    assert np.load(out)["a"].tolist() == [0, 1, 2]
    assert sorted(p.name for p in tmp_path.iterdir()) == ["curve.png", "dataset.bin"]


def test_only_write_modes(tmp_path):
    with pytest.raises(ValueError), atomic.atomic_write(tmp_path / "x", "a"):
        pass
