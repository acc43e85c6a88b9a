"""The batch dataset of `navtuner collect`: compact samples in ledger records, dataset.npz.

Every collect episode stores the tuner observations it saw (one every
`episode.tuner_period`, 2 s) inside its ledger record, `result.extra.samples`,
so a sample set is written in the same transaction as its episode and a killed
collection never leaves samples without a record or the reverse:

    {"version": 1, "n": n, "t": [s...], "pose": [[x, y, yaw]...],
     "params": [[7 values in params.NAMES order]...],
     "ego": base64(zlib(uint8 (n, bins))),  "ego_bins": bins,
     "scan": base64(zlib(uint16 (n, rays))), "scan_rays": rays}

The egocircle (already in [0, 1], range / 5.5 m) is kept as round(255 v): a
step of 5.5 / 255 = 2.2 cm. The scan is kept in millimetres (uint16; NaN as
65535), so its no-return reading range_max + 1 survives exactly.

`export` turns the ledgers of a collect run into runs/<name>/dataset.npz, one
row per sample; `training_arrays` turns that file and best_values.json into the
inputs and labels of `learn.supervised.train_supervised`, built with the same
feature functions the learned tuners call when they act.
"""

from __future__ import annotations

import base64
import json
import sqlite3
import zlib
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from navtuner_cli import atomic
from navtuner_cli import params as P
from navtuner_cli.errors import NavTunerError
from navtuner_cli.experiment.ledger import LEDGER_NAME, Ledger
from navtuner_cli.experiment.result import EpisodeResult
from navtuner_cli.runfolder import DATASET_FILE  # noqa: F401 - re-exported
from navtuner_cli.spec import EpisodeSpec

SAMPLES_VERSION = 1
_SCAN_NAN = np.iinfo(np.uint16).max
# Matching a sample's rho to a best-values table rho [m].
_RHO_TOL = 1e-6


# ------------------------------------------------------------------ samples in a record


def _pack(a: np.ndarray) -> str:
    return base64.b64encode(zlib.compress(np.ascontiguousarray(a).tobytes(), 6)).decode("ascii")


def _unpack(text: str, dtype, shape) -> np.ndarray:
    raw = zlib.decompress(base64.b64decode(text))
    return np.frombuffer(raw, dtype=dtype).reshape(shape)


def encode_samples(samples: list[dict], ego_bins: int, scan_rays: int) -> dict:
    """Compact JSON-ready form of `EpisodeRun.samples` (see the module docstring)."""
    n = len(samples)
    ego = np.zeros((n, ego_bins), dtype=np.uint8)
    scan = np.zeros((n, scan_rays), dtype=np.uint16)
    t, pose, params = [], [], []
    for i, s in enumerate(samples):
        e = np.asarray(s["egocircle"], dtype=float).reshape(-1)
        if e.shape[0] != ego_bins:
            raise ValueError(f"sample {i}: egocircle has {e.shape[0]} bins, expected {ego_bins}")
        ego[i] = np.rint(np.clip(np.nan_to_num(e, nan=1.0), 0.0, 1.0) * 255.0).astype(np.uint8)
        r = np.asarray(s["scan"], dtype=float).reshape(-1)
        if r.shape[0] != scan_rays:
            raise ValueError(f"sample {i}: scan has {r.shape[0]} rays, expected {scan_rays}")
        mm = np.rint(np.clip(np.nan_to_num(r, nan=0.0), 0.0, 65.0) * 1000.0).astype(np.uint16)
        scan[i] = np.where(np.isnan(r), _SCAN_NAN, mm)
        t.append(round(float(s["t"]), 6))
        pose.append([float(v) for v in np.asarray(s["pose"], dtype=float)[:3]])
        p = s["params"]
        values = p.as_dict() if hasattr(p, "as_dict") else dict(p)
        params.append([float(values[name]) for name in P.NAMES])
    return {
        "version": SAMPLES_VERSION,
        "n": n,
        "t": t,
        "pose": pose,
        "params": params,
        "ego": _pack(ego),
        "ego_bins": int(ego_bins),
        "scan": _pack(scan),
        "scan_rays": int(scan_rays),
    }


def decode_samples(data: dict) -> dict:
    """Arrays of an encoded sample set: t (n,), pose (n, 3), params (n, 7) float64,
    ego (n, bins) float32 in [0, 1], scan (n, rays) float32 [m] (NaN kept)."""
    if not isinstance(data, dict) or data.get("version") != SAMPLES_VERSION:
        raise ValueError(f"not a version-{SAMPLES_VERSION} sample set")
    n = int(data["n"])
    ego = _unpack(data["ego"], np.uint8, (n, int(data["ego_bins"])))
    scan_q = _unpack(data["scan"], np.uint16, (n, int(data["scan_rays"])))
    scan = scan_q.astype(np.float32) / np.float32(1000.0)
    scan[scan_q == _SCAN_NAN] = np.nan
    return {
        "t": np.asarray(data["t"], dtype=np.float64).reshape(n),
        "pose": np.asarray(data["pose"], dtype=np.float64).reshape(n, 3),
        "params": np.asarray(data["params"], dtype=np.float64).reshape(n, len(P.NAMES)),
        "ego": ego.astype(np.float32) / np.float32(255.0),
        "scan": scan,
    }


# ------------------------------------------------------------------ dataset.npz


_QUERY = (
    "SELECT key, axes, spec, json_extract(result, '$.outcome'),"
    " json_extract(result, '$.extra.samples') FROM episodes WHERE status = 'done'"
    " ORDER BY key"
)


def _records(ledger_path: Path):
    """(key, axes, spec, outcome, samples) of the done episodes, without parsing the
    driven paths (most of a record's bytes)."""
    with Ledger(ledger_path, create=False) as ledger:
        try:
            db = sqlite3.connect(str(ledger.path), timeout=60.0)
            try:
                rows = db.execute(_QUERY).fetchall()
            finally:
                db.close()
            for key, axes, spec, outcome, samples in rows:
                yield (
                    key,
                    json.loads(axes),
                    json.loads(spec),
                    outcome,
                    (None if samples is None else json.loads(samples)),
                )
        except sqlite3.OperationalError:  # an SQLite without JSON functions
            for rec in ledger.records():
                if rec["status"] != "done":
                    continue
                res = rec["result"] or {}
                yield (
                    rec["key"],
                    rec["axes"],
                    rec["spec"],
                    res.get("outcome"),
                    (res.get("extra") or {}).get("samples"),
                )


def _swept_value(axes: dict, param: str) -> float:
    for k, v in axes.items():
        if k.rsplit(".", 1)[-1] == param:
            return float(v)
    raise NavTunerError(f"a collect record of {param} has no {param} axis: {sorted(axes)}")


def export(run_dir: Path | str, parameters, out: Path | str | None = None) -> tuple[Path, int]:
    """Write dataset.npz from the ledgers run_dir/<param>/ of `parameters`.

    Arrays, one row per sample: X_ego (n, bins) float32, X_scan (n, rays)
    float32 [m], params (n, 7) applied values, rho (n,), swept (n,) parameter
    name, swept_value (n,), episode (n,) ledger key, seed (n,), outcome (n,),
    t (n,) [s], pose (n, 3); plus param_names (7,), scan_scale () = range_max + 1
    and episodes () = done episodes read. Returns (path, samples written).
    """
    run_dir = Path(run_dir)
    out = Path(out) if out is not None else run_dir / DATASET_FILE
    parts: dict[str, list] = {k: [] for k in ("ego", "scan", "params", "t", "pose")}
    meta: dict[str, list] = {k: [] for k in ("rho", "swept", "swept_value", "episode", "seed")}
    meta["outcome"] = []
    ego_bins = scan_rays = None
    scan_scale = None
    episodes = 0
    for param in parameters:
        ledger = run_dir / param / LEDGER_NAME
        if not ledger.is_file():
            raise NavTunerError(f"no collect ledger for {param} at {ledger}")
        for key, axes, spec, outcome, samples in _records(ledger):
            episodes += 1
            if samples is None:
                raise NavTunerError(
                    f"episode {key} in {ledger} has no recorded samples (not a collect episode)"
                )
            try:
                arr = decode_samples(samples)
            except (ValueError, KeyError, TypeError, zlib.error) as exc:
                raise NavTunerError(
                    f"damaged samples of episode {key} in {ledger}: {exc}"
                ) from None
            n = len(arr["t"])
            if n == 0:
                continue
            if ego_bins is None:
                ego_bins, scan_rays = arr["ego"].shape[1], arr["scan"].shape[1]
            if (arr["ego"].shape[1], arr["scan"].shape[1]) != (ego_bins, scan_rays):
                raise NavTunerError(
                    f"episode {key} in {ledger} has {arr['ego'].shape[1]} egocircle bins and "
                    f"{arr['scan'].shape[1]} scan rays; others have {ego_bins} and {scan_rays}"
                )
            scale = float(spec["sensor"]["range_max"]) + 1.0
            if scan_scale is None:
                scan_scale = scale
            elif abs(scale - scan_scale) > 1e-9:
                raise NavTunerError(f"episodes of {run_dir} use different sensor ranges")
            for k in parts:
                parts[k].append(arr[k])
            meta["rho"].append(np.full(n, float(spec["obstacles"]["rho"])))
            meta["swept"].append(np.full(n, param))
            meta["swept_value"].append(np.full(n, _swept_value(axes, param)))
            meta["episode"].append(np.full(n, key))
            meta["seed"].append(np.full(n, int(spec["seed"])))
            meta["outcome"].append(np.full(n, str(outcome)))
    if ego_bins is None:
        raise NavTunerError(f"no samples in the collect ledgers of {run_dir}: nothing to export")
    arrays = {
        "X_ego": np.concatenate(parts["ego"]).astype(np.float32),
        "X_scan": np.concatenate(parts["scan"]).astype(np.float32),
        "params": np.concatenate(parts["params"]),
        "t": np.concatenate(parts["t"]),
        "pose": np.concatenate(parts["pose"]),
        "rho": np.concatenate(meta["rho"]),
        "swept": np.concatenate(meta["swept"]).astype("U"),
        "swept_value": np.concatenate(meta["swept_value"]),
        "episode": np.concatenate(meta["episode"]).astype("U"),
        "seed": np.concatenate(meta["seed"]).astype(np.int64),
        "outcome": np.concatenate(meta["outcome"]).astype("U"),
        "param_names": np.asarray(P.NAMES),
        "scan_scale": np.float64(scan_scale),
        "episodes": np.int64(episodes),
    }
    out.parent.mkdir(parents=True, exist_ok=True)
    # a reader never sees a half-written dataset; np.savez adds .npz to a name without it
    with atomic.atomic_path(out, suffix=".npz") as tmp:
        np.savez_compressed(tmp, **arrays)
    return out, int(len(arrays["t"]))


@dataclass
class Dataset:
    """dataset.npz as arrays (see `export`)."""

    path: Path
    X_ego: np.ndarray
    X_scan: np.ndarray
    params: np.ndarray
    rho: np.ndarray
    swept: np.ndarray
    swept_value: np.ndarray
    episode: np.ndarray
    outcome: np.ndarray
    scan_scale: float

    def __len__(self) -> int:
        return int(len(self.rho))


def load(path: Path | str) -> Dataset:
    """Read dataset.npz (a file, or a collect run folder holding one)."""
    path = Path(path)
    if path.suffix != ".npz":
        path = path / DATASET_FILE
    if not path.is_file():
        raise NavTunerError(
            f"no collected dataset at {path}: run `navtuner collect` first or pass --data RUN_DIR"
        )
    try:
        with np.load(path, allow_pickle=False) as z:
            names = tuple(str(n) for n in z["param_names"])
            if names != P.NAMES:
                raise NavTunerError(f"{path} lists parameters {list(names)}, expected {P.NAMES}")
            return Dataset(
                path=path,
                X_ego=z["X_ego"],
                X_scan=z["X_scan"],
                params=z["params"],
                rho=z["rho"],
                swept=z["swept"],
                swept_value=z["swept_value"],
                episode=z["episode"],
                outcome=z["outcome"],
                scan_scale=float(z["scan_scale"]),
            )
    except NavTunerError:
        raise
    except (OSError, KeyError, ValueError, zlib.error) as exc:
        raise NavTunerError(f"unreadable dataset {path}: {exc}") from None


# ------------------------------------------------------------------ training arrays


def applied_indices(params: np.ndarray, names) -> np.ndarray:
    """Bin indices (n, len(names)) of the applied parameters of each sample, by
    `policy.networks.params_indices` (the function the tuners call), once per
    distinct parameter row."""
    from navtuner_cli.policy.networks import params_indices

    params = np.asarray(params, dtype=np.float64)
    if len(params) == 0:
        return np.zeros((0, len(names)), dtype=np.int64)
    rows, inverse = np.unique(params, axis=0, return_inverse=True)
    table = np.stack(
        [
            params_indices(P.Params(**dict(zip(P.NAMES, r.tolist(), strict=True))), names)
            for r in rows
        ]
    )
    return table[np.asarray(inverse).reshape(-1)]


def observations(data: Dataset, kind: str) -> np.ndarray:
    """The observation part of the model inputs, (n, n_obs), by `policy.networks.obs_vector`."""
    from navtuner_cli.policy.networks import obs_vector

    raw = data.X_ego if kind == "egocircle" else data.X_scan
    n = len(raw)
    flat = obs_vector(raw.reshape(-1), raw.reshape(-1), kind, data.scan_scale)
    return flat.reshape(n, -1)


def labels(rho: np.ndarray, table: dict, names, source: str = "best values") -> np.ndarray:
    """Best value of each parameter of `names` at each sample's rho, (n, len(names))."""
    rhos = np.asarray(table["rhos"], dtype=float)
    missing = [n for n in names if n not in table["parameters"]]
    if missing:
        raise NavTunerError(
            f"{source} has no best values of {', '.join(missing)} (it has "
            f"{', '.join(table['parameters'])}): collect them, e.g. collect=paper7d, "
            "or train a tuner of another tuner.space"
        )
    rho = np.asarray(rho, dtype=float)
    idx = np.abs(rho[:, None] - rhos[None, :]).argmin(axis=1) if len(rho) else np.zeros(0, int)
    off = np.abs(rhos[idx] - rho) > _RHO_TOL if len(rho) else np.zeros(0, bool)
    if off.any():
        raise NavTunerError(
            f"samples at rho {sorted(set(rho[off].tolist()))} have no entry in {source} "
            f"(rhos {rhos.tolist()})"
        )
    best = np.stack([np.asarray(table["parameters"][n]["best"], dtype=float) for n in names], 1)
    return best[idx]


def training_arrays(data: Dataset, table: dict, names, observation: str, source: str = ""):
    """(X, y): model inputs (obs vector + normalised applied bins) and best-value labels."""
    from navtuner_cli.policy.networks import build_inputs

    X = build_inputs(observations(data, observation), applied_indices(data.params, names), names)
    y = labels(data.rho, table, names, source or "best values")
    return X.astype(np.float32), y


def collect_episode(spec: EpisodeSpec) -> EpisodeResult:
    """`run_episode` that also keeps the tuner observations, in `result.extra["samples"]`."""
    from navtuner_cli.experiment.episode import simulate

    run = simulate(spec, record_samples=True)
    result = run.result
    result.extra["samples"] = encode_samples(
        run.samples, int(spec.planner.egocircle_bins), int(spec.sensor.rays)
    )
    return result


def first_samples(ledgers, keys) -> dict[str, np.ndarray]:
    """The egocircle (float32, in [0, 1]) of the first recorded sample of each done
    episode in `keys`, read from the ledgers `ledgers`; episodes without samples
    are left out."""
    want, out = set(keys), {}
    for ledger in ledgers:
        for key, _axes, _spec, _outcome, samples in _records(Path(ledger)):
            if key in want and samples is not None and key not in out:
                arr = decode_samples(samples)
                if len(arr["t"]):
                    out[key] = arr["ego"][int(np.argmin(arr["t"]))]
    return out
