"""`navtuner ship`: add a trained tuner file from a run folder to the files shipped
with the package (navtuner_cli/shipped/, `policy.shipped`).

The preset names what is shipped: a learned preset its model (the newest
models/<preset>/model.pt under the run folder, copied as weights only), the oracle
its best_values.json, a static preset its static_best.json. The manifest entry
records what trained it (by default the study whose folder holds the file:
"navtuner reproduce --scale <scale>"), the training seeds (by default the seed the
model records, else its preset's training seed), the code commit (by default the one
the study recorded for the unit that made the file, else this checkout's) and
held-out numbers.
"""

from __future__ import annotations

import subprocess
from collections.abc import Sequence
from pathlib import Path

from navtuner_cli.errors import NavTunerError
from navtuner_cli.runfolder import STUDY_STATE_FILE
from navtuner_cli.vocab import LEARNED_KINDS


def _study_of(path: Path) -> dict | None:
    """The reproduce.json of the study folder holding `path`, if any."""
    import json

    for folder in path.resolve().parents:
        state = folder / STUDY_STATE_FILE
        if state.is_file():
            try:
                return json.loads(state.read_text())
            except (OSError, ValueError):
                return None
    return None


def head_commit() -> str:
    """The commit of the checkout this code runs from, or "" outside a git checkout."""
    here = Path(__file__).resolve().parent
    try:
        out = subprocess.run(
            ["git", "-C", str(here), "rev-parse", "HEAD"], capture_output=True, text=True, timeout=10
        )
    except (OSError, subprocess.SubprocessError):
        return ""
    return out.stdout.strip() if out.returncode == 0 else ""


def study_commit(state: dict | None, preset: str, kind: str) -> str:
    """The code commit that made `preset`'s file in a study (reproduce.json): that of
    its unit (dqn/<preset>, supervised/<preset>, baselines/<preset>; the oracle's
    best values come from the collection), else the one commit every unit ran at;
    "" if the study does not say."""
    units = (state or {}).get("units") or {}
    names = {"collect"} if kind == "oracle" else {preset}
    for key, unit in units.items():
        if key.split("/")[-1] in names and isinstance(unit, dict) and unit.get("commit"):
            return str(unit["commit"])
    commits = {str(u.get("commit", "")) for u in units.values() if isinstance(u, dict)}
    return commits.pop() if len(commits) == 1 else ""


def training_seed(meta: dict, cfg, kind: str, src: Path) -> int:
    """The seed a learned tuner's file was trained with: the one its model records,
    else the one its preset's composed config `cfg` gives it (a DQN's
    tuner.dqn.train_seed, else the episode seed `seed`, which also splits a supervised
    model's validation share)."""
    if "seed" in meta:
        return int(meta["seed"])
    if kind not in LEARNED_KINDS:
        raise NavTunerError(f"{src} is a values file: give the seeds that made it (--seed)")
    own = cfg.tuner.dqn.get("train_seed") if kind == "dqn" else None
    return int(cfg.seed if own is None else own)


def source_file(run_dir: Path, tuner) -> Path:
    """The file of `tuner` in `run_dir` (or `run_dir` itself, a file): the newest
    under it, never a shipped one."""
    from navtuner_cli.tuners import lookup

    if run_dir.is_file():
        return run_dir
    if not run_dir.is_dir():
        raise NavTunerError(f"no run folder {run_dir}")
    if tuner.kind in LEARNED_KINDS:
        return lookup.model_path(tuner, run_dir, shipped=False)
    if tuner.kind == "oracle":
        return lookup.best_values_path(tuner, run_dir, shipped=False)
    return lookup.static_best_path(tuner, run_dir, shipped=False)


def ship(
    run_dir: Path | str,
    preset: str,
    *,
    trained_by: str = "",
    seeds: Sequence[int] = (),
    commit: str = "",
    held_out: dict | None = None,
    folder: Path | None = None,
    best_of: Sequence[str] = (),
):
    """Copy the trained file of `preset` from `run_dir` into the shipped folder and
    list it in the manifest; returns (manifest entry, source file). With `best_of`
    (other trainings of the same tuner, e.g. dqn_7d_s1 dqn_7d_s2 beside dqn_7d), the
    training shipped as `preset` is the one `best_training` picks among them all."""
    import dataclasses

    from navtuner_cli.config import compose, to_object
    from navtuner_cli.policy import checkpoint, shipped
    from navtuner_cli.tuners.registry import check_spec

    cfg = compose([f"tuner={preset}"])
    tuner = check_spec(to_object(cfg).tuner)
    if tuner.kind not in (*LEARNED_KINDS, "oracle", "static"):
        raise NavTunerError(f"tuner {preset} ({tuner.kind}) reads no file: nothing to ship")
    tuner = dataclasses.replace(tuner, model="", best_values="")
    chosen, note = preset, ""
    if best_of:
        if tuner.kind != "dqn":
            raise NavTunerError(f"--best-of picks among DQN trainings; {preset} is {tuner.kind}")
        candidates = list(dict.fromkeys([preset, *best_of]))
        chosen, rows = best_training(Path(run_dir).expanduser(), candidates)
        first = rows[0]
        note = (f" (training {chosen}, chosen among {', '.join(candidates)} by the final greedy "
                f"snapshot's SR on its {first['episodes']} held-out training-distribution episodes, "
                "ties by SPL)")  # fmt: skip
        held_out = {**(held_out or {}),
                    "greedy_sr_final": {r["preset"]: r["sr"] for r in rows}}  # fmt: skip
        cfg = compose([f"tuner={chosen}"])
        tuner = dataclasses.replace(check_spec(to_object(cfg).tuner), model="", best_values="")
    src = source_file(Path(run_dir).expanduser(), tuner)
    meta = checkpoint.load(src, {"kind": tuner.kind})[1] if tuner.kind in LEARNED_KINDS else {}
    if tuner.kind in LEARNED_KINDS:
        expect = {"space": tuner.space, "arch": tuner.arch, "observation": tuner.observation}
        checkpoint.check_meta(meta, expect, src)  # the preset will be able to load it
    state = _study_of(src)
    if not trained_by:
        if state is None or not state.get("scale"):
            raise NavTunerError(
                f"{src} is not in a study folder: say what trained it (--trained-by)"
            )
        trained_by = f"navtuner reproduce --scale {state['scale']}"
    trained_by += note
    if not seeds:
        seeds = [training_seed(meta, cfg, tuner.kind, src)]
    commit = commit or study_commit(state, chosen, tuner.kind) or head_commit()
    if not commit:
        raise NavTunerError("not in a git checkout: give the code commit (--commit)")
    entry = shipped.add(
        src,
        preset=preset,
        kind=tuner.kind,
        trained_by=trained_by,
        seeds=list(seeds),
        commit=commit,
        held_out=held_out,
        folder=folder,
    )
    return entry, src


def best_training(run_dir: Path | str, presets: Sequence[str]) -> tuple[str, list[dict]]:
    """Which of several trainings of one tuner ships, by a rule fixed before any
    evaluation: the highest greedy success rate of the final snapshot on the held-out
    greedy episodes (tuner.dqn.eval_seed_start onwards, 90000-90049 by default: seeds no
    evaluation uses), ties by its SPL, then by the order of `presets`. Returns the
    chosen preset and, per preset, the row it was judged by (eval_log.csv's last)."""
    import csv

    from navtuner_cli.runfolder import EVAL_LOG, MODELS_DIR

    rows = []
    for i, preset in enumerate(presets):
        log = Path(run_dir) / f"train_{preset}" / MODELS_DIR / preset / EVAL_LOG
        if not log.is_file():
            raise NavTunerError(f"no greedy learning curve for {preset}: {log} is missing")
        with open(log, newline="") as fh:
            judged = [r for r in csv.DictReader(fh) if r.get("sr")]
        if not judged:
            raise NavTunerError(f"{log} holds no evaluated snapshot")
        last = max(judged, key=lambda r: int(r["rollout"]))
        rows.append({"preset": preset, "rollout": int(last["rollout"]), "episodes": int(last["episodes"]),
                     "sr": float(last["sr"]), "spl": float(last["spl"]), "order": i})  # fmt: skip
    best = max(rows, key=lambda r: (r["sr"], r["spl"], -r["order"]))
    return best["preset"], rows
