"""Episode replay animations: one frame per recorded local cycle (`simulate(...,
frame_every=k)`), written as GIF (pillow, always there with matplotlib) or MP4
(when an `ffmpeg` executable is on PATH).

Each frame shows the world, the reference path, the robot footprint and its
trail, the look-ahead circle d_LA, the egocircle points inside it, the gaps
(the segment between a gap's two side points, and its local goal), the
candidate bands with the selected one in red, and the global plan; a strip
below draws the parameter trace over the whole episode (d_LA and f_GP always,
and every other parameter the tuner changed) with a cursor at the frame's time.

The static picture (world, reference, parameter traces) is rendered once; each
frame restores it and redraws only the moving artists (Agg blitting), so a
frame costs a few milliseconds of drawing plus the GIF palette conversion.
"""

from __future__ import annotations

import os
import shutil
import subprocess
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from navtuner_cli import atomic
from navtuner_cli import params as P
from navtuner_cli.errors import NavTunerError
from navtuner_cli.worlds.draw import draw_world

FORMATS = (".gif", ".mp4")
ALWAYS_SHOWN = ("max_depth", "planner_frequency")  # the 2D tuners' parameters


@dataclass
class AnimationInfo:
    path: Path
    frames: int
    duration: float  # playback length [s]
    sim_span: tuple[float, float]  # sim time of the first and last frame [s]
    size: tuple[int, int]  # width, height [px]
    bytes: int


def check_output(path: Path) -> str:
    """The animation format of `path` ('.gif' or '.mp4'), or a NavTunerError saying
    why it cannot be written: checked before any episode runs."""
    path = Path(path).expanduser()
    fmt = path.suffix.lower()
    if fmt not in FORMATS:
        raise NavTunerError(f"cannot write {path}: animations are .gif or .mp4 files")
    if fmt == ".mp4" and shutil.which("ffmpeg") is None:
        raise NavTunerError(f"cannot write {path}: MP4 needs ffmpeg on PATH; write a .gif instead")
    parent = path.resolve().parent
    if path.is_dir():
        raise NavTunerError(f"cannot write {path}: it is a directory")
    if not parent.is_dir():
        raise NavTunerError(f"cannot write {path}: folder {parent} does not exist")
    if not os.access(parent, os.W_OK):
        raise NavTunerError(f"cannot write {path}: folder {parent} is not writable")
    return fmt


def shown_parameters(trace: list[dict]) -> list[str]:
    """Parameters drawn in the strip: d_LA and f_GP, plus any other that changes."""
    changed = [n for n in P.NAMES if len({round(float(e[n]), 9) for e in trace}) > 1]
    return [n for n in P.NAMES if n in ALWAYS_SHOWN or n in changed]


def animate_episode(
    episode,
    out: Path,
    *,
    robot_radius: float,
    fps: float = 10.0,
    dpi: int = 80,
    zoom: float = 0.0,
    progress: Callable[[int], None] | None = None,
) -> AnimationInfo:
    """Write the animation of `episode` (an `EpisodeRun` with frames) to `out`.

    `zoom` > 0 follows the robot with a window of that half-width [m]; 0 shows the
    whole world. `progress(k)` is called after each frame. The file appears only
    when complete (written beside it, then renamed)."""
    snaps = episode.frames
    if not snaps:
        raise NavTunerError("the episode recorded no frames to animate")
    if fps <= 0:
        raise NavTunerError(f"fps must be positive, got {fps:g}")
    fmt = check_output(out)
    import matplotlib

    matplotlib.use("Agg")
    from matplotlib.backends.backend_agg import FigureCanvasAgg

    scene = _Scene(episode, robot_radius, zoom, dpi)
    canvas = FigureCanvasAgg(scene.fig)
    canvas.draw()
    background = canvas.copy_from_bbox(scene.fig.bbox)
    out = Path(out).expanduser()
    with atomic.atomic_path(out, suffix=fmt) as tmp:
        writer = _GifWriter(tmp, fps) if fmt == ".gif" else _Mp4Writer(tmp, fps)
        try:
            for k, snap in enumerate(snaps):
                if zoom > 0:  # a moving window: the world must be drawn again
                    scene.follow(snap)
                    canvas.draw()
                else:
                    canvas.restore_region(background)
                scene.update(snap, k == len(snaps) - 1)
                scene.draw_moving()
                frame = np.asarray(canvas.buffer_rgba())
                writer.add(frame)
                if progress is not None:
                    progress(k + 1)
            writer.close()
        except BaseException:
            writer.abort()
            raise
    h, w = frame.shape[:2]
    return AnimationInfo(
        path=out, frames=len(snaps), duration=len(snaps) / fps,
        sim_span=(snaps[0].t, snaps[-1].t), size=(w, h), bytes=out.stat().st_size,
    )  # fmt: skip


class _Scene:
    """The figure and its artists; `update` moves the artists to one snapshot."""

    def __init__(self, episode, robot_radius: float, zoom: float, dpi: int):
        from matplotlib.collections import LineCollection
        from matplotlib.figure import Figure
        from matplotlib.patches import Circle

        r = episode.result
        self.episode, self.zoom = episode, float(zoom)
        trace = r.param_trace or [{"t": 0.0, **episode.frames[0].params}]
        self.names = shown_parameters(trace)
        world = episode.world
        xmin, ymin, xmax, ymax = world.bounds
        side = 6.0
        aspect = 1.0 if zoom > 0 else (ymax - ymin) / (xmax - xmin)
        strip_h = 0.55 * len(self.names) + 0.45 + 0.35  # + the legend
        self.fig = fig = Figure(figsize=(side, side * aspect + strip_h + 0.5), dpi=dpi)
        gs = fig.add_gridspec(
            2 + len(self.names), 1,
            height_ratios=[side * aspect, 0.3] + [0.55] * len(self.names),
            left=0.1, right=0.97, top=0.95, bottom=0.45 / fig.get_size_inches()[1] + 0.02,
            hspace=0.25,
        )  # fmt: skip
        self.ax = ax = fig.add_subplot(gs[0])
        draw_world(world, ax)
        legend = ax.get_legend()
        if legend is not None:
            legend.remove()
        for artist in list(ax.artists):
            artist.remove()  # the scale bar crowds a small frame
        ax.set_title(
            f"{r.world} seed {r.seed}, tuner {r.tuner}: {r.outcome} at {r.time:.1f} s",
            fontsize=9,
        )
        ax.tick_params(labelsize=7)
        ax.set_xlabel("")
        ax.set_ylabel("")
        if len(episode.reference):
            ax.plot(*episode.reference.T, color="0.45", lw=0.8, ls="--", zorder=5)
        path = np.asarray(r.path, dtype=float).reshape(-1, 3)
        self.path = path

        def line(**kw):
            (h,) = ax.plot([], [], animated=True, **kw)
            return h

        self.trail = line(color="#2ca02c", lw=1.4, zorder=7)
        self.plan = line(color="#ff7f0e", lw=1.1, zorder=6)
        self.ego = line(ls="none", marker=".", ms=2.0, color="#e377c2", zorder=8)
        self.gap_goals = line(ls="none", marker="^", ms=4.5, color="#9467bd", zorder=9)
        self.chosen = line(color="#d62728", lw=2.0, zorder=9)
        self.bands = LineCollection([], colors="#1f77b4", lw=0.8, alpha=0.8, zorder=8)
        self.gaps = LineCollection([], colors="#9467bd", lw=1.6, zorder=9)
        for coll in (self.bands, self.gaps):
            coll.set_animated(True)
            ax.add_collection(coll)
        self.robot = Circle((0, 0), robot_radius, fc="#17becf", ec="k", lw=0.6, zorder=10)
        self.look = Circle((0, 0), 1.0, fill=False, ec="#e377c2", lw=0.8, ls=":", zorder=6)
        for patch in (self.robot, self.look):
            patch.set_animated(True)
            ax.add_patch(patch)
        self.heading = line(color="k", lw=1.0, zorder=11)
        self.clock = ax.text(
            0.01, 0.99, "", transform=ax.transAxes, ha="left", va="top", fontsize=8,
            zorder=12, animated=True, bbox={"fc": "white", "ec": "none", "alpha": 0.8, "pad": 1.5},
        )  # fmt: skip
        self.radius = robot_radius
        # The parameter strip: every value the tuner chose, as steps over time.
        t_end = max(float(r.time), episode.frames[-1].t, 1e-6)
        ts = np.array([e["t"] for e in trace] + [t_end])
        self.strips, self.cursors = [], []
        for i, name in enumerate(self.names):
            sax = fig.add_subplot(gs[2 + i], sharex=self.strips[0] if self.strips else None)
            vals = np.array([float(e[name]) for e in trace] + [float(trace[-1][name])])
            sax.step(ts, vals, where="post", color="#1f77b4", lw=1.2)
            lo, hi = float(vals.min()), float(vals.max())
            pad = 0.15 * (hi - lo) if hi > lo else 0.5 * max(abs(hi), 0.1)
            sax.set_ylim(lo - pad, hi + pad)
            unit = P.UNITS.get(name, "")
            sax.set_ylabel(P.SYMBOLS.get(name, name) + (f" [{unit}]" if unit else ""), fontsize=7)
            sax.tick_params(labelsize=6)
            sax.set_xlim(0.0, t_end)
            if i < len(self.names) - 1:
                sax.tick_params(labelbottom=False)
            cursor = sax.axvline(0.0, color="#d62728", lw=1.0, animated=True)
            self.strips.append(sax)
            self.cursors.append(cursor)
        self.strips[-1].set_xlabel("time [s]", fontsize=7)
        self._legend()
        self.moving = [
            self.trail, self.plan, self.look, self.bands, self.gaps, self.ego, self.chosen,
            self.gap_goals, self.robot, self.heading, self.clock,
        ]  # fmt: skip

    def _legend(self) -> None:
        from matplotlib.lines import Line2D

        def key(label, **kw):
            return Line2D([], [], label=label, **kw)

        handles = [
            key("robot", ls="none", marker="o", mfc="#17becf", mec="k", ms=6),
            key("trail", color="#2ca02c", lw=1.4),
            key("reference", color="0.45", lw=0.8, ls="--"),
            key("global plan", color="#ff7f0e", lw=1.1),
            key("d_LA circle", color="#e377c2", lw=0.8, ls=":"),
            key("egocircle points", ls="none", marker=".", color="#e377c2"),
            key("gap, goal", color="#9467bd", lw=1.6, marker="^", ms=4.5),
            key("candidate bands", color="#1f77b4", lw=0.8),
            key("selected band", color="#d62728", lw=2.0),
        ]
        self.ax.legend(
            handles=handles, loc="upper center", bbox_to_anchor=(0.5, -0.035), ncol=5,
            fontsize=6, frameon=False, handlelength=1.6, columnspacing=1.0,
        )  # fmt: skip

    def follow(self, snap) -> None:
        x, y = snap.pose[:2]
        self.ax.set_xlim(x - self.zoom, x + self.zoom)
        self.ax.set_ylim(y - self.zoom, y + self.zoom)

    def update(self, snap, last: bool) -> None:
        x, y, yaw = (float(v) for v in snap.pose[:3])
        upto = int(np.searchsorted(self.path[:, 0], snap.t, side="right")) if len(self.path) else 0
        self.trail.set_data(self.path[:upto, 1], self.path[:upto, 2])
        gp = snap.global_path if snap.global_path is not None else np.zeros((0, 2))
        self.plan.set_data(gp[:, 0], gp[:, 1])
        d_la = float(snap.params.get("max_depth", 0.0))
        self.look.set_center((x, y))
        self.look.set_radius(d_la)
        self.ego.set_data(snap.ego_points[:, 0], snap.ego_points[:, 1])
        self.gaps.set_segments(list(snap.gap_sides))
        self.gap_goals.set_data(snap.gap_points[:, 0], snap.gap_points[:, 1])
        others = [c[:, :2] for i, c in enumerate(snap.candidates) if i != snap.selected]
        self.bands.set_segments(others)
        if 0 <= snap.selected < len(snap.candidates):
            sel = snap.candidates[snap.selected]
            self.chosen.set_data(sel[:, 0], sel[:, 1])
        else:
            self.chosen.set_data([], [])
        self.robot.set_center((x, y))
        self.heading.set_data(
            [x, x + self.radius * np.cos(yaw)], [y, y + self.radius * np.sin(yaw)]
        )
        f_gp = float(snap.params.get("planner_frequency", 0.0))
        text = f"t = {snap.t:5.1f} s   d_LA {d_la:g} m   f_GP {f_gp:g} Hz   {len(snap.candidates)} bands"
        if last:
            text += f"   [{self.episode.result.outcome}]"
        self.clock.set_text(text)
        for cursor in self.cursors:
            cursor.set_xdata([snap.t, snap.t])

    def draw_moving(self) -> None:
        for artist in self.moving:
            self.ax.draw_artist(artist)
        for sax, cursor in zip(self.strips, self.cursors, strict=True):
            sax.draw_artist(cursor)


class _GifWriter:
    """Frames quantised to a palette as they come, saved by pillow at the end."""

    def __init__(self, path: Path, fps: float):
        self.path, self.fps = path, fps
        self.frames: list = []

    def add(self, rgba: np.ndarray) -> None:
        from PIL import Image

        img = Image.fromarray(np.ascontiguousarray(rgba[..., :3]))
        self.frames.append(img.quantize(colors=128, method=Image.Quantize.FASTOCTREE))

    def close(self) -> None:
        first, rest = self.frames[0], self.frames[1:]
        # GIF delays are in 10 ms steps; pillow would merge identical frames, which
        # never happens here (every frame prints its own time).
        first.save(
            self.path, save_all=True, append_images=rest, loop=0,
            duration=int(round(1000.0 / self.fps)), optimize=False, disposal=1,
        )  # fmt: skip
        self.frames = []

    def abort(self) -> None:
        self.frames = []


class _Mp4Writer:
    """Raw RGB frames piped to ffmpeg (H.264, yuv420p: plays everywhere)."""

    def __init__(self, path: Path, fps: float):
        self.path, self.fps = path, fps
        self.proc: subprocess.Popen | None = None

    def add(self, rgba: np.ndarray) -> None:
        h, w = rgba.shape[:2]
        if self.proc is None:
            cmd = [
                "ffmpeg", "-y", "-loglevel", "error", "-f", "rawvideo", "-pix_fmt", "rgb24",
                "-s", f"{w}x{h}", "-r", f"{self.fps:g}", "-i", "-",
                "-vf", "pad=ceil(iw/2)*2:ceil(ih/2)*2", "-c:v", "libx264",
                "-pix_fmt", "yuv420p", "-f", "mp4", str(self.path),
            ]  # fmt: skip
            self.proc = subprocess.Popen(cmd, stdin=subprocess.PIPE, stderr=subprocess.PIPE)
        self.proc.stdin.write(np.ascontiguousarray(rgba[..., :3]).tobytes())

    def close(self) -> None:
        if self.proc is None:
            return
        _, err = self.proc.communicate()
        if self.proc.returncode != 0:
            msg = err.decode(errors="replace").strip().splitlines()
            raise NavTunerError(f"ffmpeg failed: {msg[-1] if msg else self.proc.returncode}")

    def abort(self) -> None:
        if self.proc is not None and self.proc.poll() is None:
            self.proc.kill()
            self.proc.wait()
