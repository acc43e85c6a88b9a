"""A trained DQN tuner's dominant setting, written as a fixed-tuner preset.

The greedy learning curve of `navtuner train dqn` runs every snapshot on held-out
training-distribution episodes and records their parameter traces
(<train run>/greedy_eval/r<rollouts>/). The setting the policy held longest over
those episodes (`analysis.modes`), held for a whole episode, is the fixed setting
a learned tuner must beat to show that its switching adds anything. The preset
is a Hydra tuner file: the fixed tuner with those seven values, with a comment
saying where they come from, so that it can be evaluated beside the tuners.

Seeds: the greedy episodes use tuner.dqn.eval_seed_start .. + eval_episodes - 1
(90000-90049 by default), below every evaluation seed of the study.
"""

from __future__ import annotations

import re
from dataclasses import dataclass
from pathlib import Path

from navtuner_cli import atomic
from navtuner_cli import params as P
from navtuner_cli.errors import NavTunerError

GREEDY_DIR = "greedy_eval"
_SNAPSHOT = re.compile(r"^r(\d{6})$")


@dataclass
class ModePreset:
    name: str
    source: Path  # the train run folder
    rollouts: list[int]  # the snapshots whose episodes were read
    episodes: int
    modes: list  # analysis.modes.Mode, most held first
    params: dict  # the dominant setting as tuner.params

    def yaml(self) -> str:
        top = self.modes[0]
        snaps = (f"snapshot at {self.rollouts[0]} rollouts" if len(self.rollouts) == 1
                 else f"snapshots at {self.rollouts[0]}-{self.rollouts[-1]} rollouts")  # fmt: skip
        return fixed_preset_text(self.name, [
            f"{self.name}: the dominant setting of the greedy policy trained in",
            f"{self.source}: held {100 * top.share:.1f} % of the driven time over the",
            f"{self.episodes} held-out greedy episodes of its {snaps},",
            "held here for the whole episode by the fixed tuner.",
            f"Written by `navtuner mode-preset {self.source} --name {self.name}`.",
        ], self.params)  # fmt: skip


def fixed_preset_text(name: str, comment: list[str], params: dict) -> str:
    """A fixed-tuner preset file: `comment` (where the values come from), then the
    preset `name` holding `params` for the whole episode."""
    lines = [f"# {c}" for c in comment]
    lines += ["defaults:", "  - fixed", "  - _self_", "", f"name: {name}", "params:"]
    lines += [f"  {n}: {v}" for n, v in params.items()]
    return "\n".join(lines) + "\n"


def greedy_snapshots(train_dir: Path) -> list[tuple[int, Path]]:
    """(rollouts, ledger folder) of every evaluated greedy snapshot of a training."""
    root = Path(train_dir) / GREEDY_DIR
    found = []
    if root.is_dir():
        for p in sorted(root.iterdir()):
            m = _SNAPSHOT.match(p.name)
            if m and p.is_dir():
                found.append((int(m.group(1)), p))
    return found


def derive(train_dir: Path | str, name: str, snapshots: str = "last") -> ModePreset:
    """The dominant setting over the greedy episodes of the last snapshot (`last`)
    or of every snapshot (`all`) of the training in `train_dir`."""
    from analysis.modes import as_params, modes
    from navtuner_cli.config import check_name
    from navtuner_cli.experiment.ledger import Ledger

    check_name("preset name", name)
    train_dir = Path(train_dir)
    snaps = greedy_snapshots(train_dir)
    if not snaps:
        raise NavTunerError(
            f"no greedy snapshots evaluated under {train_dir / GREEDY_DIR}: train with "
            "tuner.dqn.eval_every > 0 (navtuner train dqn evaluates them afterwards)"
        )
    if snapshots not in ("last", "all"):
        raise NavTunerError(f"--snapshots must be last or all, got {snapshots!r}")
    chosen = snaps[-1:] if snapshots == "last" else snaps
    results = []
    for _, folder in chosen:
        with Ledger(folder, create=False) as ledger:
            results += [r["result"] for r in ledger.records() if r["status"] == "done"]
    found = [m for m in modes(results, P.NAMES) if m.seconds > 0]
    if not found:
        raise NavTunerError(f"the greedy episodes under {train_dir / GREEDY_DIR} hold no parameter trace")
    return ModePreset(name, train_dir, [r for r, _ in chosen], len(results), found,
                      as_params(found[0]))  # fmt: skip


def write(preset: ModePreset, out: Path | str) -> Path:
    out = Path(out)
    if not out.parent.is_dir():
        raise NavTunerError(f"cannot write {out}: folder {out.parent} does not exist")
    return atomic.write_text(out, preset.yaml())
