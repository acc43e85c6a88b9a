"""The BARN data: the parser on the published archive, on crafted SDF text, and the
compact file committed under conf/world/data/barn/."""

from __future__ import annotations

import io
import math
import os
import tarfile
from pathlib import Path

import numpy as np
import pytest

from navtuner_cli.errors import NavTunerError
from navtuner_cli.worlds import barn, barn_data
from navtuner_cli.worlds.scene_data import data_path

ARCHIVE = Path(os.environ.get("NAVTUNER_BARN_ARCHIVE", "/work/shared/barn/barn_worlds.tar.xz"))
needs_archive = pytest.mark.skipif(
    not ARCHIVE.is_file(),
    reason=f"the published BARN archive is not at {ARCHIVE} (set NAVTUNER_BARN_ARCHIVE)",
)


def _member(name: str) -> bytes:
    with tarfile.open(ARCHIVE) as tar:
        return tar.extractfile(f"{barn_data.ARCHIVE_ROOT}/{name}").read()


def _hand_length(cells) -> float:
    """start -> each cell (x * 0.15 - 0.075 - 4.5, y * 0.15 + 0.075 + 5.0) -> goal."""
    pts = [(-2.25, 3.0)]
    pts += [(x * 0.15 - 0.075 - 4.5, y * 0.15 + 0.075 + 5.0) for x, y in cells]
    pts.append((-2.25, 13.0))
    return sum(math.dist(a, b) for a, b in zip(pts, pts[1:], strict=False))


@needs_archive
def test_world_0_of_the_archive_has_209_cylinders_and_its_path_length():
    (w,) = barn_data.read_archive(ARCHIVE, [0])
    assert w["index"] == 0 and len(w["cylinders"]) == 209 and w["radius"] == 0.075
    # the start box: a back row and two outer columns below y = 5 m
    ys = np.array(w["cylinders"])[:, 1]
    assert int((ys < 5.0).sum()) == 94
    cells = np.load(io.BytesIO(_member("path_files/path_0.npy")))
    assert cells.shape == (43, 2)
    assert barn.path_length(w["path"]) == pytest.approx(_hand_length(cells.tolist()), abs=1e-9)
    assert barn.path_length(w["path"]) == pytest.approx(13.5923, abs=1e-4)
    # the file holds each cylinder twice: the world's models and its <state> block
    assert _member("world_0.world").decode().count("<model name='unit_cylinder_") == 418


@needs_archive
def test_the_committed_file_is_what_the_archive_gives():
    committed = barn.load_worlds()
    picks = [0, 6, 151, 250, 299]
    for w in barn_data.read_archive(ARCHIVE, picks):
        c = committed[w["index"]]
        assert c.radius == w["radius"]
        np.testing.assert_array_equal(c.cylinders, np.array(w["cylinders"]))
        np.testing.assert_array_equal(c.path, np.array(w["path"]))


@pytest.mark.slow
@needs_archive
def test_the_whole_archive_rebuilds_the_committed_file_byte_for_byte(tmp_path):
    import hashlib

    digest = hashlib.sha256(ARCHIVE.read_bytes()).hexdigest()
    out = barn_data.write(barn_data.read_archive(ARCHIVE), tmp_path / "b.json.gz", digest)
    assert out.read_bytes() == data_path(barn.DATA_FILE).read_bytes()


_MODEL = """<model name='unit_cylinder_{i}'><static>1</static>
  <pose frame=''>{x} {y} 0 0 0 0</pose><link name='link'><collision name='collision'>
  <geometry><cylinder><radius>{r}</radius><length>1</length></cylinder></geometry>
  </collision></link></model>"""
_STATE = "<model name='unit_cylinder_{i}'><pose frame=''>{x} {y} 0 0 0 0</pose></model>"


def _sdf(cyls, state=None, extra="") -> str:
    models = "".join(_MODEL.format(i=i, x=x, y=y, r=r) for i, (x, y, r) in enumerate(cyls))
    state = cyls if state is None else state
    st = "".join(_STATE.format(i=i, x=x, y=y) for i, (x, y, *_) in enumerate(state))
    return (
        "<sdf version='1.6'><world name='default'><model name='ground_plane'><static>1</static>"
        f"</model>{models}{extra}<state world_name='default'>{st}</state></world></sdf>"
    )


def test_parse_counts_each_cylinder_once_though_the_state_block_repeats_it():
    text = _sdf([(-0.075, 0.075, 0.075), (-4.425, 5.025, 0.075), (-1.2, 7.5, 0.075)])
    assert text.count("unit_cylinder_") == 6
    centres, radius = barn_data.parse_world(text)
    assert radius == 0.075
    np.testing.assert_array_equal(centres, [[-0.075, 0.075], [-4.425, 5.025], [-1.2, 7.5]])


@pytest.mark.parametrize(
    "text,match",
    [
        (_sdf([(0, 0, 0.075), (1, 1, 0.1)]), "one cylinder radius"),
        (_sdf([(0, 0, 0.075)], state=[(0, 0.5, 0.075)]), "state"),
        (
            _sdf([(0, 0, 0.075)], extra="<model name='box_1'><pose>0 0 0 0 0 0</pose></model>"),
            "unexpected model",
        ),  # fmt: skip
    ],
)
def test_parse_refuses_what_barn_worlds_do_not_hold(text, match):
    with pytest.raises(ValueError, match=match):
        barn_data.parse_world(text)


def test_an_unreadable_archive_is_a_one_line_error(tmp_path):
    bad = tmp_path / "x.tar.xz"
    bad.write_bytes(b"not an archive")
    with pytest.raises(NavTunerError, match="cannot read"):
        barn_data.read_archive(bad, [0])


def test_the_committed_file_holds_300_worlds_with_start_and_goal_on_every_path():
    worlds = barn.load_worlds()
    assert len(worlds) == 300 and [w.index for w in worlds] == list(range(300))
    assert len(worlds[0].cylinders) == 209
    counts = [len(w.cylinders) for w in worlds]
    assert (min(counts), max(counts)) == (181, 365)
    for w in worlds:
        assert w.radius == 0.075
        assert tuple(w.path[0]) == barn.START[:2] and tuple(w.path[-1]) == barn.GOAL
        # every cylinder on the 0.15 m lattice x = -4.425 + 0.15 i, y = 0.075 + 0.15 j
        gx = (w.cylinders[:, 0] + 4.425) / 0.15
        gy = (w.cylinders[:, 1] - 0.075) / 0.15
        assert np.abs(gx - np.round(gx)).max() < 1e-6 and np.abs(gy - np.round(gy)).max() < 1e-6


def test_the_mapped_paths_keep_clear_of_every_cylinder():
    # The cell mapping is the metric's: mapped this way, the generator's path keeps
    # at least 0.3 m from every cylinder centre in all 300 worlds (the cells
    # transposed, it would run through cylinders).
    for w in barn.load_worlds():
        inner = w.path[1:-1]
        d = np.hypot(inner[:, None, 0] - w.cylinders[None, :, 0],
                     inner[:, None, 1] - w.cylinders[None, :, 1])  # fmt: skip
        assert d.min() >= 0.3, w.index


def test_the_licence_and_the_credit_ship_beside_the_data():
    folder = data_path(barn.DATA_FILE).parent
    licence = (folder / "LICENSE").read_text()
    assert "MIT License" in licence and "Copyright (c) 2022 Zifan Xu" in licence
    readme = (folder / "README.md").read_text()
    for credit in ("Perille", "SSRR 2020", "github.com/Daffan/the-barn-challenge", "bf5a226f"):
        assert credit in readme
