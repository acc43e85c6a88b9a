"""`navtuner world info` and `navtuner world render` through the CLI."""

import json
import os

import numpy as np
import pytest
from typer.testing import CliRunner

from navtuner_cli.cli import app

runner = CliRunner()


def _run(*args):
    return runner.invoke(app, ["world", *args])


def test_info_json_is_the_whole_world_and_deterministic():
    a = _run("info", "obstacles.count=30", "obstacles.rho=1.25", "seed=3", "--json")
    b = _run("info", "obstacles.count=30", "obstacles.rho=1.25", "seed=3", "--json")
    c = _run("info", "obstacles.count=30", "obstacles.rho=1.25", "seed=4", "--json")
    assert a.exit_code == 0, a.output
    assert a.stdout == b.stdout and a.stdout != c.stdout
    d = json.loads(a.stdout)
    assert d["world"] == "maze" and d["seed"] == 3 and d["layout"] == 0
    assert d["requested"] == 30 and d["placed"] == len(d["obstacles"]) == 30
    assert len(d["holes"]) > 0 and d["rho"] == 1.25 and d["placement"] == "uniform"


def test_info_reports_the_five_difficulty_metrics():
    d = json.loads(_run("info", "obstacles.count=30", "seed=3", "--json").stdout)["difficulty"]
    assert set(d) == {"distance_closest_obstacle", "average_visibility", "dispersion",
                      "characteristic_dimension", "tortuosity"}  # fmt: skip
    assert 0.0 < d["distance_closest_obstacle"] < d["average_visibility"] <= 5.5
    assert d["tortuosity"] >= 1.0 and d["dispersion"] >= 0.0
    text = _run("info", "obstacles.count=30", "seed=3").stdout
    assert f"tortuosity {d['tortuosity']:.2f}" in text
    assert f"closest obstacle {d['distance_closest_obstacle']:.2f} m" in text


def test_info_text_reports_requested_and_placed():
    r = _run("info", "obstacles.count=200", "obstacles.rho=1.5", "seed=2")
    assert r.exit_code == 0, r.output
    assert "of 200 requested" in r.stdout and "placed" in r.stdout
    placed = json.loads(_run("info", "obstacles.count=200", "obstacles.rho=1.5", "seed=2",
                             "--json").stdout)["placed"]  # fmt: skip
    assert placed < 200 and f"{placed} placed of 200 requested" in r.stdout


WALL = (0.25, 0.25, 0.25)  # draw_world's wall grey
START = (0x2C / 255, 0xA0 / 255, 0x2C / 255)  # start marker green
GOAL = (0xD6 / 255, 0x27 / 255, 0x28 / 255)  # goal marker red
FREE = ((1.0, 1.0, 1.0), (1.0, 0xF4 / 255, 0xD6 / 255))  # background, obstacle zone


def _near(rgb, colour, tol=0.06) -> bool:
    return bool(np.all(np.abs(np.asarray(rgb)[:3] - np.asarray(colour)) < tol))


def _render_and_keep_the_figure(monkeypatch, tmp_path, overrides, dpi):
    """Render through the CLI; the PNG as an RGBA array, and the figure drawn (where
    its axes lie)."""
    import matplotlib.image as mpimg
    import matplotlib.pyplot as plt

    figs = []
    close = plt.close
    monkeypatch.setattr(plt, "close", lambda fig=None: (figs.append(fig), close(fig))[1])
    out = tmp_path / "w.png"
    r = _run("render", *overrides, "--out", str(out), "--dpi", str(dpi))
    assert r.exit_code == 0, r.output
    data = out.read_bytes()
    assert data[:8] == b"\x89PNG\r\n\x1a\n"
    assert len(figs) == 1
    return mpimg.imread(out), figs[0]


@pytest.mark.parametrize("world", ["maze", "campus", "sector", "office"])
def test_render_every_world_writes_a_png(tmp_path, monkeypatch, world):
    overrides = [f"world={world}", "obstacles.fraction=0.25",
                 "obstacles.types=[box_030,cylinder_d010]"]  # fmt: skip
    img, fig = _render_and_keep_the_figure(monkeypatch, tmp_path, overrides, dpi=40)
    # 7 inches high at the requested dpi, as wide as the world's aspect and a legend need.
    xmin, ymin, xmax, ymax = _build_world(overrides).bounds
    width = 7.0 * (xmax - xmin) / (ymax - ymin) + 3.0
    assert img.shape == (7 * 40, round(width * 40), 4)
    rgb = img[..., :3].reshape(-1, 3)
    share = {name: np.mean(np.all(np.abs(rgb - c) < 0.06, axis=1))
             for name, c in (("wall", WALL), ("free", FREE[0]), ("start", START), ("goal", GOAL))}  # fmt: skip
    assert share["wall"] > 0.005 and share["free"] > 0.2, share  # not blank, not all walls
    assert share["start"] > 0 and share["goal"] > 0, share


def test_barn_info_json_has_its_index_reference_path_and_difficulty():
    r = _run("info", "world=barn", "world.index=0", "--json")
    assert r.exit_code == 0, r.output
    d = json.loads(r.stdout)
    assert d["world"] == "barn" and d["index"] == 0 and d["placed"] == len(d["obstacles"]) == 209
    assert d["walls"] == [] and d["goal"] == [-2.25, 13.0]
    assert d["reference"][0] == [-2.25, 3.0] and d["reference"][-1] == [-2.25, 13.0]
    diff = d["difficulty"]
    assert all(v is not None for v in diff.values()), diff
    assert diff["tortuosity"] >= 1.0 and 0.0 < diff["distance_closest_obstacle"] < 5.5
    text = _run("info", "world=barn", "world.index=0").stdout
    assert "barn (index 0)" in text and "reference  the world's own path, 45 points, 13.59 m" in text


def test_barn_render_draws_the_cylinders_start_and_goal_where_they_are(tmp_path, monkeypatch):
    overrides = ["world=barn", "world.index=250"]
    img, fig = _render_and_keep_the_figure(monkeypatch, tmp_path, overrides, dpi=100)
    w = _build_world(overrides)
    xmin, ymin, xmax, ymax = w.bounds
    box = fig.axes[0].get_position()
    height, width = img.shape[:2]

    def pixel(x, y):
        col = (box.x0 + box.width * (x - xmin) / (xmax - xmin)) * width
        row = height - (box.y0 + box.height * (y - ymin) / (ymax - ymin)) * height
        return img[int(row), int(col)]

    cylinder = (0x27 / 255, 0x65 / 255, 0xB8 / 255)
    hits = [_near(pixel(o.x, o.y), cylinder) for o in w.obstacles]
    assert np.mean(hits) > 0.9, np.mean(hits)
    assert _near(pixel(*w.start[:2]), START) and _near(pixel(*w.goal[:2]), GOAL)
    assert any(_near(pixel(x, y), FREE[0]) for x, y in [(-5.5, 12.0), (1.0, 2.0)])


def _build_world(overrides):
    from navtuner_cli.commands import world as world_cmd

    return world_cmd._build(overrides)


def _rect_distance(p, rects):
    r = np.asarray(rects, dtype=float).reshape(-1, 4)
    dx = np.maximum.reduce([r[:, 0] - p[0], np.zeros(len(r)), p[0] - r[:, 2]])
    dy = np.maximum.reduce([r[:, 1] - p[1], np.zeros(len(r)), p[1] - r[:, 3]])
    return np.hypot(dx, dy)


@pytest.mark.parametrize("world", ["maze", "office"])
def test_render_draws_walls_free_space_start_and_goal_where_they_are(tmp_path, monkeypatch, world):
    overrides = [f"world={world}", "obstacles.fraction=0.25", "seed=3"]
    dpi = 100
    img, fig = _render_and_keep_the_figure(monkeypatch, tmp_path, overrides, dpi)
    w = _build_world(overrides)
    # Metres to pixels from the world's bounds and the axes' box alone (x to the right,
    # y up, north at the top), not from the figure's own transform.
    xmin, ymin, xmax, ymax = w.bounds
    box = fig.axes[0].get_position()
    height, width = img.shape[:2]
    px_per_m = box.width * width / (xmax - xmin)
    assert box.height * height / (ymax - ymin) == pytest.approx(px_per_m, rel=0.02)  # equal axes

    def pixel(x, y):
        col = (box.x0 + box.width * (x - xmin) / (xmax - xmin)) * width
        row = height - (box.y0 + box.height * (y - ymin) / (ymax - ymin)) * height
        return img[int(row), int(col)]

    walls = [r for r in w.true_walls if min(r[2] - r[0], r[3] - r[1]) * px_per_m >= 3]
    assert len(walls) >= 4
    grey = [_near(pixel((r[0] + r[2]) / 2, (r[1] + r[3]) / 2), WALL) for r in walls]
    assert np.mean(grey) > 0.9, np.mean(grey)

    # Free space: points far from walls, holes, obstacles, the markers and the scale bar.
    rng = np.random.default_rng(0)
    margin = 6 / px_per_m  # six pixels clear of anything drawn
    solid = [[o.x - o.size / 2, o.y - o.size / 2, o.x + o.size / 2, o.y + o.size / 2]
             for o in w.obstacles]  # fmt: skip
    free = []
    for x, y in rng.uniform((xmin, ymin), (xmax, ymax), size=(4000, 2)):
        if x < xmin + 0.3 * (xmax - xmin) and y < ymin + 0.2 * (ymax - ymin):
            continue  # the scale bar's box
        if min(np.hypot(x - m[0], y - m[1]) for m in (w.start, w.goal)) < 1.5:
            continue  # the start, its heading arrow, the goal
        rects = [r for r in (w.true_walls, w.holes, solid) if len(r)]
        if min(_rect_distance((x, y), r).min() for r in rects) > margin:
            free.append((x, y))
    assert len(free) >= 50
    background = [any(_near(pixel(x, y), c) for c in FREE) for x, y in free]
    assert np.mean(background) > 0.97, np.mean(background)

    assert _near(pixel(*w.start[:2]), START)
    assert _near(pixel(*w.goal[:2]), GOAL)


@pytest.mark.parametrize(
    "overrides, match",
    [
        (["world=moon"], "moon"),
        (["world.name=moon"], "unknown world 'moon'"),
        (["obstacles.rho=0.6"], "obstacles.rho"),
        (["obstacles.count=-5"], "obstacles.count"),
        (["obstacles.fraction=1.2"], "obstacles.fraction"),
        (["obstacles.types=[barrel]"], "obstacles.types[0] must be one of"),
        (["obstacles.count=200", "obstacles.rho=1.5", "obstacles.strict=true"], "only"),
        (["obstacles.colour=red"], "colour"),
        (["world=barn", "world.index=300"], "world.index must be in 0..299"),
        (["world=barn", "obstacles.count=5"], "world barn holds its own obstacles"),
    ],
)
def test_bad_input_exits_2_with_one_line_and_no_file(tmp_path, overrides, match):
    out = tmp_path / "w.png"
    for args in (["render", *overrides, "--out", str(out)], ["info", *overrides]):
        r = _run(*args)
        assert r.exit_code == 2, r.output
        lines = r.stderr.strip().splitlines()
        assert len(lines) == 1 and lines[0].startswith("error: ") and match in lines[0]
        assert "Traceback" not in r.output
    assert not out.exists()


def test_unwritable_output_path_exits_2(tmp_path, monkeypatch):
    missing = tmp_path / "no" / "such" / "dir" / "w.png"
    r = _run("render", "--out", str(missing))
    assert (
        r.exit_code == 2
        and "does not exist" in r.stderr
        and len(r.stderr.strip().splitlines()) == 1
    )
    assert not missing.exists()
    locked = tmp_path / "locked"
    locked.mkdir()
    os.chmod(locked, 0o500)
    # Root passes every permission check, so the folder is also refused as it is to
    # any other user: the test then takes the same path whoever runs it.
    access = os.access

    def no_write_in_locked(path, mode, *args, **kwargs):
        if mode & os.W_OK and os.path.realpath(path) == str(locked.resolve()):
            return False
        return access(path, mode, *args, **kwargs)

    try:
        with monkeypatch.context() as m:
            m.setattr(os, "access", no_write_in_locked)
            r = _run("render", "--out", str(locked / "w.png"))
        assert r.exit_code == 2 and len(r.stderr.strip().splitlines()) == 1, r.output
        assert r.stderr.strip() == f"error: cannot write {locked / 'w.png'}: permission denied"
        assert not list(locked.iterdir())
    finally:
        os.chmod(locked, 0o700)


def test_a_write_refused_after_the_check_exits_2_and_leaves_nothing(tmp_path, monkeypatch):
    """The folder looked writable, the write itself is refused (a quota, an ACL): one
    line, exit 2, neither the picture nor its temporary file left."""
    import errno
    from pathlib import Path

    out = tmp_path / "w.png"
    replace = os.replace

    # Whatever writes the picture, it is whole or absent: its last step is a rename
    # into place, refused here as a full quota or an ACL would refuse it.
    def refused(src, dst, *args, **kwargs):
        if Path(dst).parent == tmp_path:
            raise PermissionError(errno.EACCES, os.strerror(errno.EACCES), str(dst))
        return replace(src, dst, *args, **kwargs)

    monkeypatch.setattr(os, "replace", refused)
    r = _run("render", "world=office", "--out", str(out), "--dpi", "20")
    assert r.exit_code == 2, r.output
    assert r.stderr.strip() == f"error: cannot write {out}: {os.strerror(errno.EACCES)}"
    assert not list(tmp_path.iterdir())


@pytest.mark.parametrize("command", ["render", "info"])
def test_ctrl_c_is_one_line_exit_130_and_writes_nothing(command, tmp_path, monkeypatch, capsys):
    from navtuner_cli.cli import main
    from navtuner_cli.commands import world as world_cmd

    def interrupted(*a, **kw):
        raise KeyboardInterrupt

    monkeypatch.setattr(world_cmd, "_build", interrupted)
    out = tmp_path / "w.png"
    args = ["world", command, "world=office"] + (["--out", str(out)] if command == "render" else [])
    with pytest.raises(SystemExit) as exc:
        main(args)
    assert exc.value.code == 130
    lines = capsys.readouterr().err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("interrupted: ")
    assert f"`navtuner world {command} world=office" in lines[0]
    assert not out.exists() and not list(tmp_path.iterdir())
