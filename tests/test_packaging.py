"""The package installs with its Hydra configs and answers --help / --version."""

from __future__ import annotations

import os
import subprocess
import sys
import zipfile
from pathlib import Path

import pytest
from typer.testing import CliRunner

import navtuner_cli
from navtuner_cli.cli import COMMANDS, app
from navtuner_cli.config import conf_dir, load_spec

REPO = Path(__file__).resolve().parents[1]


def test_help_lists_every_sub_command_with_one_line():
    result = CliRunner().invoke(app, ["--help"])
    assert result.exit_code == 0
    for name in ("world", "run", "sweep", "collect", "train", "report", "bench"):
        assert name in COMMANDS
        assert f"│ {name} " in result.output


def test_version():
    result = CliRunner().invoke(app, ["--version"])
    assert result.exit_code == 0
    assert result.output.strip() == f"navtuner {navtuner_cli.__version__}"
    assert navtuner_cli.__version__ != "0.0.0+unknown"


def test_editable_install_finds_the_source_conf():
    assert conf_dir() == REPO / "conf"
    assert load_spec(["world=office"]).world.name == "office"


def test_help_starts_without_heavy_imports():
    code = (
        "import sys, navtuner_cli.cli; "
        "heavy = [m for m in ('torch', 'pybullet', 'matplotlib', 'pandas') if m in sys.modules]; "
        "print(','.join(heavy))"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == ""


@pytest.fixture(scope="module")
def wheel(tmp_path_factory) -> Path:
    out = tmp_path_factory.mktemp("wheel")
    subprocess.run(
        [sys.executable, "-m", "pip", "wheel", "--no-deps", "-q", "-w", str(out), str(REPO)],
        check=True,
        capture_output=True,
    )
    (path,) = out.glob("navtuner-*.whl")
    return path


def test_wheel_carries_packages_and_configs(wheel):
    names = set(zipfile.ZipFile(wheel).namelist())
    assert "navtuner_cli/conf/config.yaml" in names
    assert "navtuner_cli/conf/world/data/office.yaml" in names
    # BARN's data travels with its licence and credit
    for name in ("barn_worlds.json.gz", "LICENSE", "README.md"):
        assert f"navtuner_cli/conf/world/data/barn/{name}" in names
    assert "analysis/__init__.py" in names
    assert not any(n.startswith("tests/") for n in names)


def test_wheel_carries_the_shipped_tuner_files(wheel):
    from navtuner_cli.policy import shipped

    names = set(zipfile.ZipFile(wheel).namelist())
    assert {"navtuner_cli/shipped/manifest.json", "navtuner_cli/shipped/README.md"} <= names
    for entry in shipped.read_manifest():  # every file the manifest lists travels with it
        assert f"navtuner_cli/shipped/{entry.path}" in names


def test_wheel_installed_elsewhere_composes_from_its_own_conf(wheel, tmp_path):
    site = tmp_path / "site"
    zipfile.ZipFile(wheel).extractall(site)
    work = tmp_path / "elsewhere"
    work.mkdir()
    code = (
        "import navtuner_cli.config as c; "
        "print(c.conf_dir()); print(c.load_spec(['world=campus', 'seed=3']).world.name)"
    )
    env = {**os.environ, "PYTHONPATH": str(site)}
    out = subprocess.run(
        [sys.executable, "-c", code], cwd=work, env=env, capture_output=True, text=True, check=True
    )
    where, world = out.stdout.split()
    assert Path(where) == site / "navtuner_cli" / "conf"
    assert world == "campus"
