"""Turn the published BARN archive into the compact file the BARN world reads.

    python -m navtuner_cli.worlds.barn_data /path/to/barn_worlds.tar.xz

reads `jackal_helper/worlds/BARN/world_N.world` (Gazebo SDF) and
`path_files/path_N.npy` for N = 0..299 from the archive, without unpacking it,
and writes conf/world/data/barn/barn_worlds.json.gz: per world its cylinder
centres [m] and radius [m] and the reference path [m] (start -> the path file's
cells -> goal, mapped as the challenge's run.py maps them). The file is gzip with
no timestamp, so the same archive always gives the same bytes.

A world file lists each cylinder twice: once as a `<model>` of the world, once in
the `<state>` block that repeats every model's pose. Only the world's own models
count; the parser checks that the state block holds the same cylinders at the
same poses.
"""

from __future__ import annotations

import argparse
import gzip
import hashlib
import io
import json
import re
import tarfile
import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np

from navtuner_cli.errors import NavTunerError
from navtuner_cli.worlds import barn

ARCHIVE_ROOT = "jackal_helper/worlds/BARN"
SOURCE = {
    "dataset": "BARN, the Benchmark for Autonomous Robot Navigation (300 static worlds)",
    "paper": "D. Perille, A. Truong, X. Xiao, P. Stone, Benchmarking Metric Ground "
    "Navigation, IEEE SSRR 2020",
    "repository": "https://github.com/Daffan/the-barn-challenge",
    "commit": "bf5a226f",
    "licence": "MIT, Copyright (c) 2022 Zifan Xu (LICENSE beside this file)",
}
_CYLINDER = re.compile(r"^unit_cylinder_\d+$")


def parse_world(text: str) -> tuple[np.ndarray, float]:
    """((N, 2) cylinder centres [m], radius [m]) of one SDF world file's text.

    Raises ValueError on anything the BARN worlds do not hold: a model other than
    the ground plane and the cylinders, cylinders of several radii, a non-zero
    height, roll, pitch or yaw, or a state block that disagrees with the models."""
    world = ET.fromstring(text).find("world")
    if world is None:
        raise ValueError("no <world> element")
    centres, radii, names = [], set(), []
    for model in world.findall("model"):
        name = model.get("name", "")
        if name == "ground_plane":
            continue
        if not _CYLINDER.match(name):
            raise ValueError(f"unexpected model {name!r}")
        pose = [float(v) for v in model.find("pose").text.split()]
        if any(v != 0.0 for v in pose[2:]):
            raise ValueError(f"{name}: pose {pose} is not a plain ground position")
        radius = model.find("link/collision/geometry/cylinder/radius")
        if radius is None:
            raise ValueError(f"{name}: no cylinder collision geometry")
        radii.add(float(radius.text))
        centres.append(pose[:2])
        names.append(name)
    if len(set(names)) != len(names):
        raise ValueError("a cylinder name appears twice among the world's models")
    if len(radii) != 1:
        raise ValueError(f"expected one cylinder radius, found {sorted(radii)}")
    state = {
        m.get("name"): [float(v) for v in m.find("pose").text.split()[:2]]
        for m in world.findall("state/model")
        if _CYLINDER.match(m.get("name", ""))
    }
    if state and (set(state) != set(names) or any(
        not np.allclose(state[n], c) for n, c in zip(names, centres, strict=True)
    )):  # fmt: skip
        raise ValueError("the <state> block's cylinders differ from the world's models")
    return np.asarray(centres, dtype=float).reshape(-1, 2), radii.pop()


def read_archive(archive: Path | str, indices=None) -> list[dict]:
    """The worlds `indices` (default: all 300) of the archive, in that order, each as
    {index, cylinders, radius, path} (plain lists)."""
    indices = list(range(barn.WORLDS)) if indices is None else [int(i) for i in indices]
    archive = Path(archive)
    try:
        tar = tarfile.open(archive)
    except (OSError, tarfile.TarError) as exc:
        raise NavTunerError(f"cannot read {archive}: {exc}") from None
    # One pass in archive order: an xz stream cannot seek, so reading members by
    # name would decompress the archive again for each of them.
    wanted = {f"{ARCHIVE_ROOT}/world_{i}.world" for i in indices}
    wanted |= {f"{ARCHIVE_ROOT}/path_files/path_{i}.npy" for i in indices}
    files: dict[str, bytes] = {}
    try:
        with tar:
            for member in tar:
                if member.isfile() and member.name.removeprefix("./") in wanted:
                    files[member.name.removeprefix("./")] = tar.extractfile(member).read()
    except (OSError, tarfile.TarError, EOFError) as exc:
        raise NavTunerError(f"cannot read {archive}: {exc}") from None
    worlds = []
    for i in indices:
        world_text = files.get(f"{ARCHIVE_ROOT}/world_{i}.world")
        path_bytes = files.get(f"{ARCHIVE_ROOT}/path_files/path_{i}.npy")
        if world_text is None or path_bytes is None:
            raise NavTunerError(f"{archive} lacks world {i} or its path file")
        try:
            centres, radius = parse_world(world_text.decode("utf-8"))
        except (ValueError, ET.ParseError) as exc:
            raise NavTunerError(f"{archive}: world_{i}.world: {exc}") from None
        cells = np.load(io.BytesIO(path_bytes), allow_pickle=False)
        if cells.ndim != 2 or cells.shape[1] != 2:
            raise NavTunerError(f"{archive}: path_{i}.npy is not an (n, 2) array of cells")
        path = barn.reference_path(cells)
        worlds.append(
            {
                "index": i,
                "radius": radius,
                "cylinders": np.round(centres, 6).tolist(),
                "path": np.round(path, 6).tolist(),
            }
        )
    return worlds


def write(worlds: list[dict], out: Path | str, archive_sha256: str) -> Path:
    """The compact file: gzip (no timestamp) of one JSON document."""
    out = Path(out)
    doc = {
        "format": 1,
        "source": {**SOURCE, "archive_sha256": archive_sha256},
        "start": list(barn.START),
        "goal": list(barn.GOAL),
        "worlds": worlds,
    }
    blob = json.dumps(doc, separators=(",", ":")).encode()
    buf = io.BytesIO()
    with gzip.GzipFile(filename="", mode="wb", fileobj=buf, mtime=0, compresslevel=9) as f:
        f.write(blob)
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_bytes(buf.getvalue())
    return out


def main(argv: list[str] | None = None) -> int:
    from navtuner_cli.worlds.scene_data import data_path

    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("archive", type=Path, help="barn_worlds.tar.xz as published")
    ap.add_argument("--out", type=Path, default=data_path(barn.DATA_FILE), help="file to write")
    args = ap.parse_args(argv)
    try:
        worlds = read_archive(args.archive)
        digest = hashlib.sha256(args.archive.read_bytes()).hexdigest()
        out = write(worlds, args.out, digest)
    except NavTunerError as exc:
        print(f"error: {exc}")
        return 2
    counts = [len(w["cylinders"]) for w in worlds]
    print(f"wrote {out}: {len(worlds)} worlds, {min(counts)}-{max(counts)} cylinders each")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
