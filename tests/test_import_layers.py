"""Imports point one way (docs/ARCHITECTURE.md): every module of the project
imports only from its own package or from packages below it, and no two
modules import each other, directly or through others.

The layers, bottom to top (a package may import any package on a lower row,
never one on its own row except itself, never one above):

    base        navtuner_cli's top-level modules (errors, params, spec, ...)
    worlds
    sim, nav
    policy
    tuners
    config
    experiment
    learn, analysis
    pipelines
    commands
    cli

Imports inside functions count the same as those at the top of a module.
"""

from __future__ import annotations

import ast
from collections import defaultdict
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]

LAYERS: tuple[tuple[str, ...], ...] = (
    ("base",),
    ("worlds",),
    ("sim", "nav"),
    ("policy",),
    ("tuners",),
    ("config",),
    ("experiment",),
    ("learn", "analysis"),
    ("pipelines",),
    ("commands",),
    ("cli",),
)
RANK = {pkg: i for i, row in enumerate(LAYERS) for pkg in row}
SUBPACKAGES = {p for row in LAYERS for p in row} - {"base", "config", "cli", "analysis"}


def module_name(path: Path, root: Path = ROOT) -> str:
    parts = list(path.relative_to(root).with_suffix("").parts)
    if parts[-1] == "__init__":
        parts = parts[:-1]
    return ".".join(parts)


def package_of(module: str) -> str | None:
    """The layer package of a project module, or None for anything else."""
    parts = module.split(".")
    if parts[0] == "analysis":
        return "analysis"
    if parts[0] != "navtuner_cli":
        return None
    if len(parts) == 1:
        return "base"  # the package itself: its version and start-up check
    if parts[1] in SUBPACKAGES:
        return parts[1]
    if parts[1] in ("config", "cli"):
        return parts[1]
    return "base"


def imported_modules(path: Path, root: Path = ROOT) -> set[str]:
    """Every project module `path` imports, at any depth, absolute or relative.
    `from pkg import name` counts both pkg and pkg.name (name may be a module)."""
    found = set()
    here = module_name(path, root).split(".")
    for node in ast.walk(ast.parse(path.read_text(), str(path))):
        if isinstance(node, ast.Import):
            found.update(a.name for a in node.names)
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = here if path.name == "__init__.py" else here[:-1]
                base = base[: len(base) - (node.level - 1)]
                module = ".".join([*base, *([node.module] if node.module else [])])
            else:
                module = node.module or ""
            found.add(module)
            found.update(f"{module}.{a.name}" for a in node.names)
    return found


def project_files(root: Path = ROOT) -> list[Path]:
    return sorted([*root.glob("navtuner_cli/**/*.py"), *root.glob("analysis/**/*.py")])


def violations(root: Path = ROOT) -> list[str]:
    """Imports from a package on the same row (other than itself) or above."""
    bad = []
    for f in project_files(root):
        src = package_of(module_name(f, root))
        wrong = defaultdict(list)  # package imported against the layers -> what of it
        for m in sorted(imported_modules(f, root)):
            dst = package_of(m)
            if dst is not None and dst != src and RANK[dst] >= RANK[src]:
                wrong[dst].append(m)
        bad += [f"{f.relative_to(root)}: {', '.join(ms)} ({src} -> {dst})" for dst, ms in wrong.items()]
    return bad


def _existing(module: str, modules: set[str]) -> str | None:
    """The project module an import names: `a.b.c` may be module a.b's name c."""
    while module:
        if module in modules:
            return module
        module = module.rpartition(".")[0]
    return None


def cycles(root: Path = ROOT) -> list[list[str]]:
    """Module-level import cycles (strongly connected groups of two or more)."""
    files = project_files(root)
    modules = {module_name(f, root) for f in files}
    graph = defaultdict(set)
    for f in files:
        me = module_name(f, root)
        for m in imported_modules(f, root):
            target = _existing(m, modules)
            # A package's __init__ is imported on the way to any of its modules; only
            # an import of the package itself (or of a name it defines) is an edge to it.
            if target and target != me and not me.startswith(target + "."):
                graph[me].add(target)
    index, low, stack, on, out = {}, {}, [], set(), []

    def visit(v):  # Tarjan's strongly connected components
        index[v] = low[v] = len(index)
        stack.append(v)
        on.add(v)
        for w in graph[v]:
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            group = []
            while True:
                w = stack.pop()
                on.discard(w)
                group.append(w)
                if w == v:
                    break
            if len(group) > 1:
                out.append(sorted(group))

    for v in sorted(modules):
        if v not in index:
            visit(v)
    return out


def test_every_layer_package_exists():
    for pkg in SUBPACKAGES:
        assert (ROOT / "navtuner_cli" / pkg / "__init__.py").is_file(), pkg
    assert (ROOT / "analysis" / "__init__.py").is_file()
    # Every folder of the package is a layer: a new one must be placed in LAYERS.
    folders = {p.name for p in (ROOT / "navtuner_cli").iterdir() if (p / "__init__.py").is_file()}
    assert folders <= SUBPACKAGES, folders - SUBPACKAGES


def test_imports_point_down():
    assert violations() == []


def test_no_import_cycles():
    assert cycles() == []


def _tree(tmp_path: Path, files: dict[str, str]) -> Path:
    for name, text in files.items():
        p = tmp_path / name
        p.parent.mkdir(parents=True, exist_ok=True)
        p.write_text(text)
    return tmp_path


def test_the_check_sees_lazy_and_relative_imports(tmp_path):
    root = _tree(
        tmp_path,
        {
            "navtuner_cli/__init__.py": "",
            "navtuner_cli/learn/__init__.py": "",
            "navtuner_cli/learn/m.py": "def f():\n    from analysis import figures\n"
            "    from ..pipelines import study\n    import navtuner_cli.learn.dqn\n",
        },
    )
    found = imported_modules(root / "navtuner_cli/learn/m.py", root)
    assert {"analysis", "analysis.figures", "navtuner_cli.pipelines.study"} <= found
    assert "navtuner_cli.learn.dqn" in found


@pytest.mark.parametrize(
    ("where", "line", "expected"),
    [
        # an upward import, top level and lazy
        ("navtuner_cli/worlds/w.py", "from navtuner_cli.config import conf_dir\n", "worlds -> config"),
        ("navtuner_cli/nav/n.py", "def f():\n    import navtuner_cli.tuners.base\n", "nav -> tuners"),
        # a peer on the same row
        ("analysis/a.py", "from navtuner_cli.learn import dqn\n", "analysis -> learn"),
        ("navtuner_cli/sim/s.py", "from navtuner_cli.nav import costmap\n", "sim -> nav"),
        # the base reaching up
        ("navtuner_cli/params.py", "from navtuner_cli.worlds import base\n", "base -> worlds"),
    ],
)
def test_an_added_upward_import_fails(tmp_path, where, line, expected):
    root = _tree(tmp_path, {where: line})
    found = violations(root)
    assert len(found) == 1 and expected in found[0], found


def test_a_downward_import_passes(tmp_path):
    root = _tree(
        tmp_path,
        {
            "navtuner_cli/pipelines/p.py": "from analysis import figures\nfrom navtuner_cli import params\n",
            "analysis/a.py": "from navtuner_cli.experiment import ledger\n",
        },
    )
    assert violations(root) == []


def test_a_cycle_is_found(tmp_path):
    root = _tree(
        tmp_path,
        {
            "navtuner_cli/nav/a.py": "from navtuner_cli.nav.b import g\n",
            "navtuner_cli/nav/b.py": "def g():\n    from navtuner_cli.nav import a\n",
        },
    )
    assert cycles(root) == [["navtuner_cli.nav.a", "navtuner_cli.nav.b"]]
