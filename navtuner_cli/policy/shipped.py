"""The tuner files shipped with the package: navtuner_cli/shipped/.

A fresh clone (or an installed wheel) has trained tuners without training any:
when neither the tuner config nor the runs folder names a file, the lookup
(`tuners.lookup`) falls back to the shipped one of the tuner's preset. The folder:

    manifest.json                  {"version": 1, "files": [entry, ...]}
    models/<preset>/model.pt       a learned tuner's weights (no optimiser, no buffer)
    best_values.json               the oracle's best-value curves (and the warm start's)
    static_best.json               the static tuner's best fixed parameters

Every file is listed in the manifest with its provenance: the preset and kind it
serves, what trained it (`trained_by`, e.g. "navtuner reproduce --scale paper"),
the training seeds, the code commit, its sha256 and held-out numbers (free-form).
A listed file that is missing or whose bytes do not match its sha256 is refused
with one line when a tuner would read it; a file that is not listed is never used.

`add` copies a trained file in (a model as weights only, `weights_only`) and
records its entry; `navtuner ship` calls it.
"""

from __future__ import annotations

import datetime as _dt
import hashlib
import json
import shutil
from dataclasses import asdict, dataclass, field
from pathlib import Path

from navtuner_cli import atomic
from navtuner_cli.errors import NavTunerError
from navtuner_cli.runfolder import (
    BEST_VALUES_FILE,
    MODEL_FILE,
    MODELS_DIR,
    SHIPPED_DIR,
    SHIPPED_MANIFEST,
    STATIC_BEST_FILE,
)
from navtuner_cli.vocab import LEARNED_KINDS

# The folder itself; tests point it elsewhere (monkeypatch ROOT).
ROOT = Path(__file__).resolve().parents[1] / SHIPPED_DIR
VERSION = 1

# The fields of a manifest entry and their types (`held_out`: whatever numbers the
# training's held-out evaluation gave, e.g. {"sr": 0.82, "episodes": 500}).
FIELDS = {
    "path": str,
    "preset": str,
    "kind": str,
    "trained_by": str,
    "seeds": list,
    "commit": str,
    "sha256": str,
    "held_out": dict,
    "added": str,
}

# What a shipped model keeps: the network state a tuner loads ...
WEIGHT_KEYS = {"dqn": ("online",), "classifier": ("net",), "regressor": ("net",)}
# ... and the metadata it checks and builds the network from (policy.networks.model_meta),
# plus where it came from.
META_KEYS = (
    "kind", "space", "arch", "observation", "n_obs", "names", "net",
    "library",  # a DQN over library members: its members (policy.actions.Members)
    "code_version", "created", "config_hash", "study",
)  # fmt: skip


@dataclass(frozen=True)
class Entry:
    """One shipped file as the manifest lists it."""

    path: str  # relative to the shipped folder, with '/'
    preset: str
    kind: str
    trained_by: str
    seeds: list = field(default_factory=list)
    commit: str = ""
    sha256: str = ""
    held_out: dict = field(default_factory=dict)
    added: str = ""

    def file(self, folder: Path | None = None) -> Path:
        return (folder or ROOT) / self.path

    def provenance(self) -> str:
        """'shipped, trained by navtuner reproduce --scale paper at 1a2b3c4d5e6f'."""
        at = f" at {self.commit[:12]}" if self.commit else ""
        return f"shipped, trained by {self.trained_by}{at}"


def layout_path(kind: str, preset: str) -> str:
    """Where a file of `kind` for `preset` lives in the folder."""
    if kind in LEARNED_KINDS:
        return f"{MODELS_DIR}/{preset}/{MODEL_FILE}"
    if kind == "oracle":
        return BEST_VALUES_FILE
    if kind == "static":
        return STATIC_BEST_FILE
    raise NavTunerError(f"a {kind} tuner reads no file: there is nothing to ship for it")


def sha256(path: Path) -> str:
    h = hashlib.sha256()
    with open(path, "rb") as fh:
        for block in iter(lambda: fh.read(1 << 20), b""):
            h.update(block)
    return h.hexdigest()


def manifest_path(folder: Path | None = None) -> Path:
    return (folder or ROOT) / SHIPPED_MANIFEST


def read_manifest(folder: Path | None = None) -> list[Entry]:
    """The manifest's entries, its structure checked; one-line NavTunerError naming the
    first problem. A folder without a manifest ships nothing."""
    path = manifest_path(folder)
    if not path.is_file():
        return []
    try:
        data = json.loads(path.read_text())
    except (OSError, ValueError) as exc:
        raise NavTunerError(f"cannot read {path}: {str(exc).splitlines()[0]}") from None

    def bad(why: str):
        raise NavTunerError(f"invalid shipped manifest {path}: {why}")

    if not isinstance(data, dict) or data.get("version") != VERSION:
        bad(f"want a mapping with version {VERSION}")
    files = data.get("files")
    if not isinstance(files, list):
        bad("'files' must be a list")
    entries, seen = [], set()
    for i, e in enumerate(files):
        if not isinstance(e, dict):
            bad(f"files[{i}] is not a mapping")
        missing = [k for k in FIELDS if k not in e]
        if missing:
            bad(f"files[{i}] lacks {', '.join(missing)}")
        extra = sorted(set(e) - set(FIELDS))
        if extra:
            bad(f"files[{i}] has unknown fields {', '.join(extra)}")
        for k, t in FIELDS.items():
            if not isinstance(e[k], t):
                bad(f"files[{i}].{k} must be a {t.__name__}")
        entry = Entry(**e)
        try:
            want = layout_path(entry.kind, entry.preset)
        except NavTunerError as exc:
            bad(f"files[{i}]: {exc}")
        if entry.path != want:
            bad(f"files[{i}] ({entry.preset}, {entry.kind}) must be at {want}, not {entry.path}")
        if len(entry.sha256) != 64 or any(c not in "0123456789abcdef" for c in entry.sha256):
            bad(f"files[{i}].sha256 is not a sha256 hex digest")
        if not all(isinstance(s, int) and not isinstance(s, bool) for s in entry.seeds):
            bad(f"files[{i}].seeds must be integers")
        if entry.path in seen:
            bad(f"{entry.path} is listed twice")
        seen.add(entry.path)
        entries.append(entry)
    return entries


def _write_manifest(entries: list[Entry], folder: Path | None = None) -> Path:
    data = {"version": VERSION, "files": [asdict(e) for e in sorted(entries, key=lambda e: e.path)]}
    return atomic.write_json(manifest_path(folder), data, indent=1)


def verified(entry: Entry, folder: Path | None = None) -> Path:
    """The entry's file, refused (one line) when it is missing or its bytes are not
    the ones the manifest lists."""
    path = entry.file(folder)
    if not path.is_file():
        raise NavTunerError(
            f"shipped file {path} is listed in {manifest_path(folder)} but missing"
        )
    got = sha256(path)
    if got != entry.sha256:
        raise NavTunerError(
            f"shipped file {path} does not match its manifest: sha256 {got[:12]}..., "
            f"listed {entry.sha256[:12]}...; restore it or ship it again"
        )
    return path


def find(kind: str, preset: str, folder: Path | None = None) -> Entry | None:
    """The shipped entry a tuner of `kind` and `preset` reads, or None. A model is the
    preset's own; best_values.json and static_best.json serve every preset."""
    want = layout_path(kind, preset)
    for e in read_manifest(folder):
        if e.path == want:
            return e
    return None


def check(folder: Path | None = None) -> list[Entry]:
    """Every entry verified, and no file in the folder left unlisted."""
    folder = folder or ROOT
    entries = read_manifest(folder)
    for e in entries:
        verified(e, folder)
    listed = {e.path for e in entries}
    for p in sorted(folder.rglob("*")):
        rel = p.relative_to(folder).as_posix()
        if p.is_file() and p.name not in (SHIPPED_MANIFEST, "README.md") and rel not in listed:
            raise NavTunerError(f"{p} is in the shipped folder but not in its manifest")
    return entries


def weights_only(src: Path, dest: Path, kind: str) -> Path:
    """Copy a model checkpoint keeping only the network state and the metadata a
    tuner loads it with (no optimiser state, target network, replay buffer, counters
    or paths of the machine that trained it)."""
    from navtuner_cli.policy import checkpoint

    state, meta = checkpoint.load(src, {"kind": kind})
    keys = WEIGHT_KEYS[kind]
    missing = [k for k in keys if k not in state]
    if missing:
        raise NavTunerError(f"model {src} holds no {', '.join(missing)} state")
    return checkpoint.save(
        dest, {k: state[k] for k in keys}, {k: meta[k] for k in META_KEYS if k in meta}
    )


def add(
    src: Path,
    *,
    preset: str,
    kind: str,
    trained_by: str,
    seeds: list[int],
    commit: str,
    held_out: dict | None = None,
    folder: Path | None = None,
) -> Entry:
    """Copy `src` into the shipped folder (a model as weights only, a values file as
    it is, after reading it back) and list it in the manifest, replacing an older
    entry of the same path."""
    from navtuner_cli.policy import bestvalues, static_best

    folder = folder or ROOT
    src = Path(src)
    if not trained_by.strip():
        raise NavTunerError(
            "say what trained the file (trained_by), e.g. 'navtuner reproduce --scale paper'"
        )
    entries = read_manifest(folder)  # a damaged manifest is refused before anything is copied
    rel = layout_path(kind, preset)
    dest = folder / rel
    dest.parent.mkdir(parents=True, exist_ok=True)
    if kind in LEARNED_KINDS:
        weights_only(src, dest, kind)
    else:
        (bestvalues.read if kind == "oracle" else static_best.read)(src)
        with atomic.atomic_path(dest) as tmp:
            shutil.copyfile(src, tmp)
    entry = Entry(
        path=rel,
        preset=preset,
        kind=kind,
        trained_by=trained_by,
        seeds=[int(s) for s in seeds],
        commit=commit,
        sha256=sha256(dest),
        held_out=dict(held_out or {}),
        added=_dt.datetime.now(_dt.UTC).isoformat(timespec="seconds"),
    )
    _write_manifest([e for e in entries if e.path != rel] + [entry], folder)
    return entry
