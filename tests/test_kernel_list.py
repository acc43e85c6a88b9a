"""The kernel list that lets a fresh install compile on several cores at once
(navtuner_cli/experiment/kernels.json, `experiment.kernels`): up to date with the kernels the
compile episode uses, and handed out callees first, each once."""

import json
import subprocess
import sys
from concurrent.futures import Future

import pytest

from navtuner_cli.experiment import kernels as KC

USED = """
import json
from numba.core.registry import CPUDispatcher
import gc
from navtuner_cli.experiment.kernels import compile_episode
compile_episode()
out = []
for d in gc.get_objects():
    if isinstance(d, CPUDispatcher) and d.py_func.__module__.startswith("navtuner_cli."):
        for sig in d.signatures:
            out.append([d.py_func.__module__, d.py_func.__qualname__, str(tuple(sig))])
print(json.dumps(out))
"""


def test_the_list_names_every_kernel_of_the_compile_episode_with_its_types():
    """A process that runs the compile episode with the kernels in the cache holds, per
    kernel, the argument types it was called with from Python (a callee loaded inside
    its caller's cached code shows none): each must be listed with those types, and
    each listed kernel that no other calls must be among them. (The slow test below
    checks the callees too, from an empty cache.)"""
    kernels = KC.read_list()
    assert kernels, "navtuner_cli/experiment/kernels.json is missing or of another numba version"
    listed = {(k.module, k.qualname, str(KC.decode_args(k.args))) for k in kernels}
    called = {c for k in kernels for c in k.calls}
    roots = {(k.module, k.qualname, str(KC.decode_args(k.args)))
             for i, k in enumerate(kernels) if i not in called}  # fmt: skip
    out = subprocess.run([sys.executable, "-c", USED], capture_output=True, text=True, check=True)
    used = {tuple(x) for x in json.loads(out.stdout.strip().splitlines()[-1])}
    hint = "write it again: python -m navtuner_cli.experiment.kernels record"
    assert used - listed == set(), f"kernels missing from the list; {hint}"
    assert roots - used == set(), f"listed kernels the episode no longer calls; {hint}"
    for i, k in enumerate(kernels):  # the recorded calls point inside the list
        assert all(0 <= c < len(kernels) and c != i for c in k.calls)
        assert callable(KC.dispatcher(k).py_func)


def test_a_list_of_another_numba_version_is_not_used(tmp_path):
    path = tmp_path / "kernels.json"
    path.write_text(json.dumps({"numba": "0.0.1", "kernels": [
        {"module": "m", "qualname": "f", "args": KC.encode_args(()), "seconds": 1.0, "calls": []}]}))  # fmt: skip
    assert KC.read_list(path) is None
    assert KC.read_list(tmp_path / "none.json") is None
    assert KC.compile_all(2, kernels=[]) is False  # nothing listed: first use compiles


def _kernels(edges: dict[int, list[int]], seconds: dict[int, float]) -> list:
    return [KC.Kernel("m", f"k{i}", KC.encode_args(()), seconds.get(i, 1.0), edges.get(i, []))
            for i in range(max([*edges, *seconds]) + 1)]  # fmt: skip


class FakePool:
    """Futures that finish in submission order, one per `wait` call; records what was
    running together."""

    def __init__(self):
        self.running: list = []
        self.together: list[set] = []

    def submit(self, i):
        f = Future()
        f.kernel = i
        self.running.append(f)
        self.together.append({g.kernel for g in self.running})
        return f

    def wait(self, futures):
        first = self.running.pop(0)
        first.set_result(None)
        return {first}


def test_each_kernel_is_handed_out_once_after_everything_it_calls():
    # 0 calls 1 and 2; 1 calls 3; 2 calls 3; 4 is on its own and slow
    kernels = _kernels({0: [1, 2], 1: [3], 2: [3]}, {4: 10.0})
    pool = FakePool()
    order = KC.schedule(kernels, pool.submit, pool.wait, slots=2)
    assert sorted(order) == [0, 1, 2, 3, 4]
    pos = {k: n for n, k in enumerate(order)}
    for i, k in enumerate(kernels):
        for c in k.calls:
            assert pos[c] < pos[i]
    # a kernel is never submitted while a kernel it calls is still running
    for running in pool.together:
        for i in running:
            assert not set(kernels[i].calls) & (running - {i})
    assert max(len(r) for r in pool.together) == 2  # both slots used


def test_the_longest_chain_goes_first():
    # chain 0 <- 1 <- 2 (3 s in all) beside a lone 2.5 s kernel 3: the chain's leaf first
    kernels = _kernels({1: [0], 2: [1]}, {0: 1.0, 1: 1.0, 2: 1.0, 3: 2.5})
    assert KC.priorities(kernels) == [3.0, 2.0, 1.0, 2.5]
    pool = FakePool()
    assert KC.schedule(kernels, pool.submit, pool.wait, slots=1)[0] == 0


@pytest.mark.slow
def test_after_the_parallel_compile_the_episode_compiles_nothing(tmp_path):
    """In a fresh cache: compile_all on 2 workers, then the compile episode finds
    every kernel it uses in the cache, callees included (about half a minute to a
    minute): a listed callee whose argument types are out of date would compile here."""
    code = """
import sys
from numba.core import event
from navtuner_cli.experiment import kernels as KC
assert KC.compile_all(2)
rec = event.RecordingListener()
event.register("numba:compile", rec)
from navtuner_cli.experiment.kernels import compile_episode
compile_episode()
mine = {ev.data["dispatcher"].py_func.__qualname__ for _, ev in rec.buffer
        if ev.is_start and ev.data["dispatcher"].py_func.__module__.startswith("navtuner_cli.")}
print(sorted(mine))
"""
    env = {**__import__("os").environ, "NUMBA_CACHE_DIR": str(tmp_path)}
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=env,
                         check=True)  # fmt: skip
    assert out.stdout.strip().splitlines()[-1] == "[]"


def test_no_more_compile_processes_than_the_chain_can_use(monkeypatch):
    made = []

    class Pool:  # stands in for loky's executor: records its size, runs nothing
        def __init__(self, max_workers, env):
            made.append(max_workers)

        def submit(self, *args):
            f = Future()
            f.set_result(0.0)
            return f

        def shutdown(self, wait):
            pass

    import joblib.externals.loky as loky

    monkeypatch.setattr(loky, "ProcessPoolExecutor", Pool)
    kernels = _kernels({1: [0]}, {0: 1.0})
    assert KC.compile_all(64, kernels=kernels) is True
    assert KC.compile_all(1, kernels=kernels) is False  # one process: first use compiles
    assert made == [KC.MAX_WORKERS]


def test_a_recording_gives_each_kernel_its_callees_and_its_own_seconds():
    """Nested compile events: a package kernel's own time excludes the package kernels
    compiled inside it, keeps numba's own overloads compiled inside it, and each
    (kernel, types) is one entry however often it is seen."""
    from types import SimpleNamespace

    def fn(module, qualname):
        return SimpleNamespace(py_func=SimpleNamespace(__module__=module, __qualname__=qualname))

    outer = fn("navtuner_cli.nav.a", "outer")
    inner = fn("navtuner_cli.nav.b", "inner")
    numba_own = fn("numba.np.arrayobj", "ol_np_empty.<locals>.impl")

    def ev(d, start, args=("int64",)):
        return SimpleNamespace(data={"dispatcher": d, "args": args}, is_start=start)

    buffer = [
        (0.0, ev(outer, True)),
        (1.0, ev(numba_own, True)), (1.5, ev(numba_own, False)),  # 0.5 s, stays outer's
        (2.0, ev(inner, True)), (5.0, ev(inner, False)),  # 3 s, inner's own
        (6.0, ev(outer, False)),
        (7.0, ev(inner, True)), (8.0, ev(inner, False)),  # the same kernel and types again
        (9.0, ev(inner, True, ("float64",))), (9.5, ev(inner, False, ("float64",))),
    ]  # fmt: skip
    kernels = KC.record_from_events(buffer)
    assert [(k.qualname, KC.decode_args(k.args)) for k in kernels] == [
        ("outer", ("int64",)), ("inner", ("int64",)), ("inner", ("float64",))]  # fmt: skip
    assert kernels[0].calls == [1] and kernels[1].calls == [] and kernels[2].calls == []
    assert [k.seconds for k in kernels] == [3.0, 4.0, 0.5]
