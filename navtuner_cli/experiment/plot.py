"""Picture of one episode: world, driven path coloured by time, reference path,
and the local planner's gaps and candidates at a few moments (zoomed panels)."""

from __future__ import annotations

import io
from pathlib import Path

import numpy as np

from navtuner_cli.worlds.draw import draw_world


def plot_episode(episode, out: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.collections import LineCollection

    r = episode.result
    snaps = episode.snapshots
    n = len(snaps)
    fig = plt.figure(figsize=(11, 6.5 if n else 6), constrained_layout=True)
    grid = fig.add_gridspec(2, max(2, (n + 1) // 2) + 2)
    ax = fig.add_subplot(grid[:, :2])
    draw_world(episode.world, ax)
    if len(episode.reference):
        ax.plot(*episode.reference.T, color="0.35", lw=1.0, ls="--", label="reference path", zorder=6)
    path = np.asarray(r.path, dtype=float).reshape(-1, 3)
    if len(path) > 1:
        seg = np.stack([path[:-1, 1:], path[1:, 1:]], axis=1)
        lc = LineCollection(seg, cmap="viridis", lw=2.0, zorder=7)
        lc.set_array(path[:-1, 0])
        ax.add_collection(lc)
        fig.colorbar(lc, ax=ax, shrink=0.6, label="time [s]", location="bottom")
    for k, s in enumerate(snaps):
        ax.annotate(f"{k + 1}", s.pose[:2], color="k", fontsize=8, weight="bold", zorder=9,
                    xytext=(4, 4), textcoords="offset points")  # fmt: skip
    ax.set_title(
        f"{r.world} seed {r.seed}, {r.tuner}: {r.outcome} in {r.time:.1f} s, "
        f"path {r.path_length:.1f} m (l_min {r.l_min:.1f} m)",
        fontsize=10,
    )
    handles, labels = ax.get_legend_handles_labels()
    ax.legend(handles, labels, loc="upper left", bbox_to_anchor=(1.01, 1.0), fontsize=7, frameon=False)

    span = 1.0 + max([float(r.param_trace[0]["max_depth"])] + [_reach(s) for s in snaps])
    for k, s in enumerate(snaps):
        sub = fig.add_subplot(grid[k % 2, 2 + k // 2])
        draw_world(episode.world, sub)
        sub.get_legend().remove()
        if s.global_path is not None:
            sub.plot(*s.global_path.T, color="#ff7f0e", lw=1.2, label="global plan", zorder=6)
        for i, cand in enumerate(s.candidates):
            chosen = i == s.selected
            sub.plot(cand[:, 0], cand[:, 1], color="#d62728" if chosen else "#1f77b4",
                     lw=2.0 if chosen else 0.8, alpha=1.0 if chosen else 0.7, zorder=7)  # fmt: skip
        if len(s.gap_points):
            sub.plot(*s.gap_points.T, "^", color="#9467bd", ms=5, zorder=8, label="gap goals")
        sub.plot(*s.pose[:2], "o", color="k", ms=4, zorder=9)
        sub.set_xlim(s.pose[0] - span, s.pose[0] + span)
        sub.set_ylim(s.pose[1] - span, s.pose[1] + span)
        sub.set_title(f"{k + 1}: t = {s.t:.0f} s, {len(s.candidates)} candidates", fontsize=8)
        sub.set_xlabel("x [m]", fontsize=7)
        sub.set_ylabel("y [m]", fontsize=7)
        sub.tick_params(labelsize=6)
        for artist in list(sub.artists):
            artist.remove()  # the scale bar is too big for a zoomed panel
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=120)
    plt.close(fig)
    Path(out).write_bytes(buf.getvalue())


def _reach(snapshot) -> float:
    pts = [c[:, :2] for c in snapshot.candidates if len(c)]
    if not pts:
        return 0.0
    return float(np.max(np.hypot(*(np.concatenate(pts) - snapshot.pose[:2]).T)))
