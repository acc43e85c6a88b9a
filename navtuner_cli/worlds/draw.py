"""Top-down drawing of a World on a matplotlib Axes (matplotlib imported lazily)."""

from __future__ import annotations

# Drawing style per obstacle type: face colour.
_TYPE_COLOURS = {
    "cylinder_r015": "#1f77b4",
    "box_030": "#d62728",
    "box_015": "#ff7f0e",
    "cylinder_d030": "#2ca02c",
    "cylinder_d010": "#9467bd",
    "cylinder_d015": "#2765b8",
}



def _title(world) -> str:
    if world.index is not None:  # a benchmark world: its obstacles are the dataset's
        from navtuner_cli.worlds.barn import path_length

        ref = "" if world.reference is None else f" | reference {path_length(world.reference):.2f} m"
        return (
            f"{world.name} world {world.index} | seed {world.seed}\n"
            f"obstacles: {world.placed} (the world's own){ref}"
        )
    dens = f"rho {world.rho:g} m" if world.placement == "uniform" else "rho per region"
    head = f"{world.name}" + (f" layout {world.layout}" if world.name == "maze" else "")
    return (
        f"{head} | seed {world.seed} | {dens} ({world.placement})\n"
        f"obstacles: {world.requested} requested, {world.placed} placed"
        + (f" | {len(world.holes)} holes" if len(world.holes) else "")
    )


def draw_world(world, ax) -> None:
    """Draw a world top-down on a matplotlib Axes (metres)."""
    import numpy as np
    from matplotlib.collections import PatchCollection
    from matplotlib.lines import Line2D
    from matplotlib.patches import Circle, Patch, Rectangle

    xmin, ymin, xmax, ymax = world.bounds
    handles = []
    if len(world.zones) and world.placed:
        ax.add_collection(
            PatchCollection(
                [Rectangle((z[0], z[1]), z[2] - z[0], z[3] - z[1]) for z in world.zones],
                facecolor="#fff4d6", edgecolor="none", zorder=0,
            )
        )  # fmt: skip
        handles.append(Patch(facecolor="#fff4d6", label="obstacle zone"))
    if world.placement == "nonuniform" and world.rho_regions is not None and world.placed:
        ny, nx = world.rho_regions.shape
        ax0, ay0, ax1, ay1 = world.region_area
        wx, wy = (ax1 - ax0) / nx, (ay1 - ay0) / ny
        for iy in range(ny):
            for ix in range(nx):
                ax.text(
                    ax0 + (ix + 0.5) * wx, ay0 + (iy + 0.5) * wy,
                    f"{world.rho_regions[iy, ix]:g}", ha="center", va="center",
                    fontsize=7, color="0.55", zorder=1,
                )  # fmt: skip
        for k in range(nx + 1):
            ax.plot([ax0 + k * wx] * 2, [ay0, ay1], color="0.8", lw=0.5, zorder=1)
        for k in range(ny + 1):
            ax.plot([ax0, ax1], [ay0 + k * wy] * 2, color="0.8", lw=0.5, zorder=1)
    walls = world.true_walls
    ax.add_collection(
        PatchCollection(
            [Rectangle((r[0], r[1]), r[2] - r[0], r[3] - r[1]) for r in walls],
            facecolor="0.25", edgecolor="none", zorder=2,
        )
    )  # fmt: skip
    handles.append(Patch(facecolor="0.25", label="wall"))
    if len(world.holes):
        ax.add_collection(
            PatchCollection(
                [Rectangle((r[0], r[1]), r[2] - r[0], r[3] - r[1]) for r in world.holes],
                facecolor="#ffd0d0", edgecolor="#d62728", lw=0.6, linestyle="--", zorder=2,
            )
        )  # fmt: skip
        handles.append(
            Patch(
                facecolor="#ffd0d0",
                edgecolor="#d62728",
                linestyle="--",
                label="hole (not on known map)",
            )
        )
    by_type: dict[str, list] = {}
    for o in world.obstacles:
        if o.shape == "box":
            patch = Rectangle((o.x - o.size / 2, o.y - o.size / 2), o.size, o.size)
        else:
            patch = Circle((o.x, o.y), o.size / 2)
        by_type.setdefault(o.type, []).append(patch)
    for t, patches in sorted(by_type.items()):
        colour = _TYPE_COLOURS.get(t, "k")
        ax.add_collection(
            PatchCollection(patches, facecolor=colour, edgecolor="k", lw=0.3, zorder=3)
        )
        handles.append(Patch(facecolor=colour, edgecolor="k", label=f"{t} ({len(patches)})"))
    if world.reference is not None and len(world.reference):
        ref = world.reference
        # The dataset's own path (BARN's path file: its length sets the score); the
        # episode picture adds the true-map shortest path as "reference path".
        label = "dataset path (score)"
        ax.plot(ref[:, 0], ref[:, 1], color="#ff7f0e", lw=1.2, ls=":", zorder=4, label=label)
        handles.append(Line2D([], [], color="#ff7f0e", lw=1.2, ls=":", label=label))
    sx, sy, syaw = world.start
    ax.plot([sx], [sy], marker="o", ms=9, color="#2ca02c", mec="k", zorder=5)
    ax.annotate(
        "", xy=(sx + 0.8 * np.cos(syaw), sy + 0.8 * np.sin(syaw)), xytext=(sx, sy),
        arrowprops={"arrowstyle": "->", "color": "#2ca02c", "lw": 1.5}, zorder=5,
    )  # fmt: skip
    ax.plot([world.goal[0]], [world.goal[1]], marker="*", ms=14, color="#d62728", mec="k", zorder=5)
    handles.append(Line2D([], [], marker="o", ls="", color="#2ca02c", mec="k", label="start"))
    handles.append(Line2D([], [], marker="*", ls="", ms=12, color="#d62728", mec="k", label="goal"))

    ax.set_xlim(xmin, xmax)
    ax.set_ylim(ymin, ymax)
    ax.set_aspect("equal")
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    span = xmax - xmin
    bar = next(b for b in (1, 2, 5, 10, 20, 50) if b >= span / 8)
    from mpl_toolkits.axes_grid1.anchored_artists import AnchoredSizeBar

    ax.add_artist(
        AnchoredSizeBar(ax.transData, bar, f"{bar} m", loc="lower left", pad=0.4,
                        frameon=True, size_vertical=span / 200)
    )  # fmt: skip
    ax.legend(
        handles=handles, loc="upper left", bbox_to_anchor=(1.01, 1.0), fontsize=8, frameon=False
    )
    ax.set_title(_title(world), fontsize=10)
