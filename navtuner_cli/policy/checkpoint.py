"""Model and training checkpoints: one file = tensors + plain metadata.

A checkpoint is a dict `{"format", "version", "meta", "state"}` written with
`torch.save` and read back with `torch.load(..., weights_only=True)`, so loading
a file never runs pickled code. `state` holds tensors (numpy arrays are stored as
tensors and come back as tensors), nested in dicts/lists; `meta` holds only
str/int/float/bool/None, lists and str-keyed dicts.

Writes are atomic (`navtuner_cli.atomic`: a temporary file in the same folder,
then `os.replace`): a
training process killed mid-save leaves the previous checkpoint intact.

`load(path, expect=...)` refuses, with a one-line `NavTunerError`, a missing or
unreadable file and a model whose metadata does not fit the tuner (another
kind, parameter space, observation size, architecture, observation type).
"""

from __future__ import annotations

import datetime as _dt
import hashlib
import json
from pathlib import Path
from typing import Any

import numpy as np

from navtuner_cli import atomic
from navtuner_cli.errors import NavTunerError

FORMAT = "navtuner-checkpoint"
VERSION = 1

_PLAIN = (str, int, float, bool, type(None))


def code_version() -> str:
    from navtuner_cli import __version__

    return str(__version__)


def config_hash(config: Any) -> str:
    """Stable short hash of a plain-data (or dataclass) training configuration."""
    import dataclasses

    if dataclasses.is_dataclass(config) and not isinstance(config, type):
        config = dataclasses.asdict(config)
    blob = json.dumps(config, sort_keys=True, separators=(",", ":"), default=str)
    return hashlib.sha256(blob.encode()).hexdigest()[:16]


def standard_meta(**meta) -> dict:
    """`meta` plus the fields every checkpoint carries (code version, time)."""
    out = {
        "code_version": code_version(),
        "created": _dt.datetime.now(_dt.UTC).isoformat(timespec="seconds"),
    }
    out.update(meta)
    return out


def _check_plain(value, where: str = "meta") -> None:
    if isinstance(value, _PLAIN):
        return
    if isinstance(value, list | tuple):
        for i, v in enumerate(value):
            _check_plain(v, f"{where}[{i}]")
        return
    if isinstance(value, dict):
        for k, v in value.items():
            if not isinstance(k, str):
                raise TypeError(f"checkpoint {where} has a non-str key {k!r}")
            _check_plain(v, f"{where}.{k}")
        return
    raise TypeError(f"checkpoint {where} is a {type(value).__name__}, not plain data")


def _to_tensors(value):
    import torch

    if isinstance(value, np.ndarray):
        return torch.from_numpy(np.ascontiguousarray(value))
    if isinstance(value, dict):
        return {k: _to_tensors(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [_to_tensors(v) for v in value]
    if isinstance(value, np.generic):
        return value.item()
    return value


def save(path, state: dict, meta: dict) -> Path:
    """Write `state` (tensors, numpy arrays, plain values) and `meta` (plain data)."""
    import torch

    meta = {k: (list(v) if isinstance(v, tuple) else v) for k, v in meta.items()}
    _check_plain(meta)
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    payload = {"format": FORMAT, "version": VERSION, "meta": meta, "state": _to_tensors(state)}
    # 0o600: the mode these files always had (they were written through mkstemp)
    with atomic.atomic_write(path, "wb", perms=0o600, fsync=True) as fh:
        torch.save(payload, fh)
    return path


def load(path, expect: dict | None = None) -> tuple[dict, dict]:
    """(state, meta) of a checkpoint; `expect` maps metadata keys to the value
    (or a tuple of accepted values) the caller needs."""
    import torch

    path = Path(path)
    if not path.is_file():
        raise NavTunerError(f"model file not found: {path}")
    try:
        payload = torch.load(path, map_location="cpu", weights_only=True)
    except Exception as exc:
        reason = str(exc).strip().splitlines()[0] if str(exc).strip() else type(exc).__name__
        raise NavTunerError(f"cannot read model file {path}: {reason[:200]}") from None
    if not isinstance(payload, dict) or payload.get("format") != FORMAT:
        raise NavTunerError(f"{path} is not a NavTuner checkpoint")
    if payload.get("version") != VERSION:
        raise NavTunerError(
            f"{path} has checkpoint version {payload.get('version')!r}; this code reads {VERSION}"
        )
    meta, state = payload.get("meta"), payload.get("state")
    if not isinstance(meta, dict) or not isinstance(state, dict):
        raise NavTunerError(f"{path} is a damaged NavTuner checkpoint (no meta/state)")
    check_meta(meta, expect or {}, path)
    return state, meta


def check_meta(meta: dict, expect: dict, path) -> None:
    for key, want in expect.items():
        have = meta.get(key)
        accepted = want if isinstance(want, tuple) else (want,)
        if have not in accepted:
            shown = " or ".join(repr(w) for w in accepted)
            raise NavTunerError(
                f"model {path} was trained for {key}={have!r}, but this tuner needs {key}={shown}"
            )
