"""The package drops numba's cached kernels when its sources change."""

import os

from navtuner_cli import _kernel_cache


def _tree(tmp_path):
    root = tmp_path / "pkg"
    (root / "sub" / "__pycache__").mkdir(parents=True)
    (root / "__pycache__").mkdir()
    (root / "a.py").write_text("from numba import njit\n")
    (root / "sub" / "b.py").write_text("x = 1\n")
    return root


def _cache_files(root):
    files = [
        root / "__pycache__" / "a.f-1.py311.nbi",
        root / "sub" / "__pycache__" / "b.g-3.py311.1.nbc",
    ]
    for f in files:
        f.write_bytes(b"cached")
    return files


def test_cached_kernels_are_removed_when_a_source_changes(tmp_path):
    root = _tree(tmp_path)
    files = _cache_files(root)
    assert _kernel_cache.check(root)  # no stamp yet: whatever is cached is untrusted
    assert not any(f.exists() for f in files)
    files = _cache_files(root)
    assert not _kernel_cache.check(root)  # unchanged sources: the cache stays
    assert all(f.exists() for f in files)
    b = root / "sub" / "b.py"
    b.write_text("x = 2\n")
    st = b.stat()
    os.utime(b, ns=(st.st_atime_ns, st.st_mtime_ns + 1_000_000))
    assert _kernel_cache.check(root)  # a callee's file changed: every cached kernel goes
    assert not any(f.exists() for f in files)
    other = root / "__pycache__" / "a.cpython-311.pyc"
    other.write_bytes(b"bytecode")
    (root / "c.py").write_text("y = 3\n")
    assert _kernel_cache.check(root) and other.exists()  # only numba's files are removed


def _refuse_writes_under(root, monkeypatch):
    """Make every write under `root` fail as a read-only install refuses it, for any
    user: root ignores permission bits, so chmod alone would not refuse it there."""
    import errno
    import pathlib

    def refused(path):
        raise PermissionError(errno.EACCES, os.strerror(errno.EACCES), str(path))

    def guard(orig):
        def call(self, *args, **kwargs):
            if pathlib.Path(self).is_relative_to(root):
                refused(self)
            return orig(self, *args, **kwargs)

        return call

    for name in ("unlink", "mkdir", "write_text", "write_bytes", "touch", "rename", "replace"):
        monkeypatch.setattr(pathlib.Path, name, guard(getattr(pathlib.Path, name)))
    real_replace = os.replace

    def replace(src, dst, *args, **kwargs):
        if pathlib.Path(dst).is_relative_to(root):
            refused(dst)
        return real_replace(src, dst, *args, **kwargs)

    monkeypatch.setattr(os, "replace", replace)


def test_a_read_only_tree_is_left_alone(tmp_path, monkeypatch):
    root = _tree(tmp_path)
    files = _cache_files(root)
    (root / "a.py").write_text("from numba import njit  # changed\n")  # stale kernels
    for d in (root / "__pycache__", root / "sub" / "__pycache__", root / "sub", root):
        d.chmod(0o555)
    _refuse_writes_under(root, monkeypatch)
    try:
        assert not _kernel_cache.check(root)  # nothing removed: it says so, and does not raise
        assert all(f.exists() for f in files)
        assert sorted(p.name for p in (root / "__pycache__").iterdir()) == [files[0].name]
        _kernel_cache.mark_warm(root)  # does not raise either, and marks nothing
        assert not _kernel_cache.is_warm(root)
    finally:
        monkeypatch.undo()
        for d in (root, root / "sub", root / "__pycache__", root / "sub" / "__pycache__"):
            d.chmod(0o755)


def test_warm_mark_holds_until_a_source_changes(tmp_path):
    root = _tree(tmp_path)
    assert not _kernel_cache.is_warm(root)
    _kernel_cache.mark_warm(root)
    assert _kernel_cache.is_warm(root)
    (root / "sub" / "b.py").write_text("x = 22\n")
    assert not _kernel_cache.is_warm(root)


def test_kernels_compile_once_with_a_short_fixed_tuner_episode(tmp_path, monkeypatch):
    """`compile_kernels` runs one short episode (fixed tuner: a learned one would load
    its model) and then nothing until the sources change."""
    import dataclasses

    from navtuner_cli.experiment import episode, kernels
    from navtuner_cli.spec import EpisodeSpec, TunerSpec

    monkeypatch.setattr(_kernel_cache, "ROOT", _tree(tmp_path))
    ran = []
    monkeypatch.setattr(episode, "simulate", lambda spec: ran.append(spec))
    spec = EpisodeSpec(tuner=TunerSpec(name="dqn_7d", kind="dqn", space="7d"), seed=7)
    assert kernels.compile_kernels(spec) is True
    assert kernels.compile_kernels(spec) is False
    assert len(ran) == 1
    assert ran[0].tuner == TunerSpec() and ran[0].seed == 7
    assert ran[0].episode.timeout == kernels.COMPILE_EPISODE_TIME
    assert dataclasses.replace(ran[0], tuner=spec.tuner, episode=spec.episode) == spec
