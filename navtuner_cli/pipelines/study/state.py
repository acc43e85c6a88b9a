"""The study's state, reproduce.json: which units finished, with their measured
wall times, and which units a rerun (or `--only`) may run now.
"""

from __future__ import annotations

import dataclasses
import json
from collections.abc import Sequence
from pathlib import Path

from navtuner_cli import atomic
from navtuner_cli.errors import NavTunerError
from navtuner_cli.pipelines.study.units import Study
from navtuner_cli.runfolder import STUDY_STATE_FILE as STATE_FILE


def read_state(out: Path) -> dict | None:
    path = Path(out) / STATE_FILE
    if not path.is_file():
        return None
    try:
        state = json.loads(path.read_text())
        if not isinstance(state, dict) or not isinstance(state.get("units"), dict):
            raise ValueError("not a study state")
    except (OSError, ValueError) as exc:
        raise NavTunerError(f"{path} is damaged ({exc}); move it away to start over") from None
    return state


def write_state(out: Path, state: dict) -> None:
    atomic.write_json(out / STATE_FILE, state, indent=1, sort_keys=True)


# What a unit reads from earlier stages: a DQN unit the collection's best values
# (warm start), an evaluation every trained model, the report every evaluation.
NEEDS = {
    "collect": (),
    "supervised": ("collect",),
    "dqn": ("collect",),
    "baselines": ("dqn",),
    "evaluate": ("collect", "supervised", "dqn", "baselines"),
    "report": ("evaluate",),
}


def select(study: Study, only: Sequence[str], state: dict | None = None) -> Study:
    """The study with only the units `only` names (unit names such as dqn/dqn_7d, or
    stage names such as dqn); refused when a named unit needs an earlier stage's unit
    that is neither done (in `state`) nor named too."""
    if not only:
        return study
    names = [u.name for u in study.units]
    wanted: list[str] = []
    for item in only:
        hit = [u.name for u in study.units if item in (u.name, u.stage)]
        if not hit:
            raise NavTunerError(
                f"--only {item}: no such unit or stage in the {study.scale} study; "
                f"units: {', '.join(names)}"
            )
        wanted += [h for h in hit if h not in wanted]
    done = {k for k, v in ((state or {}).get("units") or {}).items() if v.get("done")}
    keep = [u for u in study.units if u.name in wanted]
    for u in keep:
        needs = () if u.info.get("kind") == "static" else NEEDS[u.stage]  # a search needs none
        missing = [
            v.name for v in study.units
            if v.stage in needs and v.name not in done and v.name not in wanted
        ]  # fmt: skip
        if missing:
            raise NavTunerError(
                f"--only {u.name} needs {', '.join(missing)} of the study, not done yet: "
                "name it too, or run it first"
            )
    return dataclasses.replace(study, units=keep)


def check_resumable(study: Study) -> dict | None:
    """The existing state of `study.out`, refused when it holds another study: another
    scale, other overrides or another set of evaluated tuners (--tuner)."""
    state = check_folder(study.out, study.scale, study.overrides)
    tuners = study.evaluation["tuners"]
    if state is not None and state.get("tuners", tuners) != tuners:
        raise NavTunerError(
            f"{study.out} evaluates the tuners {state['tuners']}, now {tuners}: "
            "use the same --tuner options or another --out"
        )
    return state


def check_folder(out: Path, scale: str, overrides: list[str]) -> dict | None:
    state = read_state(out)
    if state is None:
        if out.exists() and (not out.is_dir() or any(out.iterdir())):
            raise NavTunerError(
                f"{out} exists and holds no {STATE_FILE}: not a study folder; use another --out"
            )
        return None
    if state.get("scale") != scale:
        raise NavTunerError(
            f"{out} holds a {state.get('scale')} study, not {scale}: use another --out"
        )
    if state.get("overrides", []) != overrides:
        raise NavTunerError(
            f"{out} was run with overrides {state.get('overrides')}, now {overrides}: "
            "use the same overrides or another --out"
        )
    return state
