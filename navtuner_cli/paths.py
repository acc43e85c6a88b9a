"""Where the project's files are: the Hydra config directory and the runs folder."""

from __future__ import annotations

import os
from pathlib import Path

from navtuner_cli.errors import NavTunerError


def conf_dir() -> Path:
    """The Hydra config directory, from a wheel (package data) or a source tree."""
    here = Path(__file__).resolve().parent
    for candidate in (here / "conf", here.parent / "conf"):
        if (candidate / "config.yaml").is_file():
            return candidate
    raise NavTunerError(f"cannot find the config directory next to {here}")


def runs_dir(cfg) -> Path:
    """The runs folder of a composed config (`paths.runs_dir`, `~` expanded)."""
    return Path(os.path.expanduser(str(cfg.paths.runs_dir)))
