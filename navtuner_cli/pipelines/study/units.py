"""What a study is made of: its scales and stages, its units of work and their costs."""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

from navtuner_cli.errors import NavTunerError
from navtuner_cli.runfolder import STUDY_STATE_FILE as STATE_FILE  # noqa: F401 - re-exported
from navtuner_cli.vocab import LEARNED_KINDS, MADE_BY_STUDY_KINDS, SCALES

STAGES = ("collect", "supervised", "dqn", "baselines", "evaluate", "report")
RATES_FILE = "rates.yaml"  # conf/reproduce/rates.yaml: reference rates, when nothing is measured
WORKERS = (4, 8, 16, 32)  # the cluster sizes --plan projects by default
STATE_VERSION = 1
# Tuner kinds whose files (best values) the study itself makes whatever the preset;
# the learned kinds' files it makes only for the presets it trains.
MADE_HERE = MADE_BY_STUDY_KINDS
LEARNED = LEARNED_KINDS
# What the stages set themselves: a shared override of these would change what one
# stage means (the collection's grid, the evaluation's scenes, levels and seeds).
OWNED_PREFIXES = ("tuner", "sweep", "collect", "world", "seed")
OWNED_KEYS = (
    "obstacles.rho", "obstacles.count", "obstacles.fraction", "obstacles.placement",
    "obstacles.types",
)  # fmt: skip



@dataclass(frozen=True)
class Cost:
    """`amount` units at the seconds-per-unit rate `key`; `parallel` costs are episodes
    spread over the executor's workers (they shrink with more workers)."""

    key: str
    amount: float
    parallel: bool


@dataclass
class Unit:
    stage: str
    name: str  # unique, e.g. "dqn/dqn_7d", "evaluate/maze"
    overrides: list[str]  # the stage's own overrides (the study's are added when run)
    episodes: int = 0
    rollouts: int = 0
    costs: list[Cost] = field(default_factory=list)
    info: dict = field(default_factory=dict)  # what the stage needs besides overrides


@dataclass
class Study:
    scale: str
    out: Path
    overrides: list[str]  # the user's, passed to every stage (executor=..., seed=...)
    units: list[Unit]
    evaluation: dict
    description: str = ""
    inputs: dict = field(default_factory=dict)  # files copied in: path in the study -> source
    id: str = ""  # recorded in reproduce.json and in every model the study trains

    def stage_overrides(self, unit: Unit) -> list[str]:
        # The study's folder after the user's overrides: a paths.runs_dir given there
        # places the default --out and the measured rates, never a stage's files. Its
        # tuners read only what it made or copied in: no shipped files, and no model
        # another study trained (paths.study, checked against the model's metadata).
        own = [f"paths.runs_dir={self.out}", "paths.shipped=false"]
        if self.id:
            own.append(f"paths.study={self.id}")
        ovs = [*self.overrides, *own, *unit.overrides]
        if unit.stage == "evaluate" and self.conf_dir.is_dir():
            # The presets the study derives itself (baselines) live in its own folder.
            ovs.append(f"hydra.searchpath=['file://{self.conf_dir}']")  # quoted: any path
        return ovs

    @property
    def conf_dir(self) -> Path:
        """The study's own config folder: the tuner presets its baselines stage writes."""
        return self.out / "conf"


def scale_path(scale: str) -> Path:
    from navtuner_cli.paths import conf_dir

    if scale not in SCALES:
        raise NavTunerError(f"unknown scale {scale!r}; use {', '.join(SCALES)}")
    return conf_dir() / "reproduce" / f"{scale}.yaml"


def new_id(scale: str) -> str:
    """A study's id: its scale and 12 random hex digits, e.g. paper-3f2a9c01b7d4."""
    import uuid

    return f"{scale}-{uuid.uuid4().hex[:12]}"


def load_yaml(path: Path) -> dict:
    from omegaconf import OmegaConf

    try:
        data = OmegaConf.to_container(OmegaConf.load(path), resolve=True)
    except Exception as exc:  # a damaged scale file: one line
        raise NavTunerError(f"cannot read {path}: {str(exc).strip().splitlines()[0]}") from None
    if not isinstance(data, dict):
        raise NavTunerError(f"{path} is not a mapping")
    return data
