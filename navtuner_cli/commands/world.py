"""`navtuner world`: build a world from overrides, print it or draw it."""

from __future__ import annotations

import io
import json
import math
import os
from pathlib import Path
from typing import Annotated

import typer

from navtuner_cli import atomic
from navtuner_cli.commands import overrides_argument
from navtuner_cli.errors import NavTunerError
from navtuner_cli.worlds.draw import draw_world

app = typer.Typer(
    name="world",
    help="Build a world from config overrides; print it or draw it.",
    no_args_is_help=True,
)

OverridesArg = overrides_argument("world=office obstacles.fraction=0.5 seed=3")


def _fail(exc: NavTunerError):
    typer.echo(f"{exc.label}: {exc}", err=True)
    raise typer.Exit(exc.exit_code)


def _build(overrides: list[str] | None, with_spec: bool = False):
    from navtuner_cli.config import load_spec
    from navtuner_cli.worlds.build import world_from_spec

    spec = load_spec(list(overrides or []))
    world = world_from_spec(spec)
    return (world, spec) if with_spec else world


# How `world info` prints each difficulty metric: label, unit.
_DIFFICULTY_TEXT = {
    "distance_closest_obstacle": ("closest obstacle", " m"),
    "average_visibility": ("visibility", " m"),
    "dispersion": ("dispersion", ""),
    "characteristic_dimension": ("characteristic dimension", " m"),
    "tortuosity": ("tortuosity", ""),
}


def _check_writable(out: Path) -> None:
    parent = out.expanduser().resolve().parent
    if out.exists() and out.is_dir():
        raise NavTunerError(f"cannot write {out}: it is a directory")
    if not parent.is_dir():
        raise NavTunerError(f"cannot write {out}: directory {parent} does not exist")
    if not os.access(parent, os.W_OK) or (out.exists() and not os.access(out, os.W_OK)):
        raise NavTunerError(f"cannot write {out}: permission denied")


@app.command("render")
def render(
    overrides: OverridesArg = None,
    out: Annotated[Path, typer.Option("--out", "-o", help="PNG file to write.")] = Path(
        "world.png"
    ),
    dpi: Annotated[int, typer.Option(help="Resolution of the picture [dots per inch].")] = 120,
) -> None:
    """Draw a world top-down: walls, holes, obstacles by type, start and goal."""
    from navtuner_cli.commands import resumable

    try:
        with resumable(f"{out} was not written; `{{command}}` draws it again"):
            _render(overrides, out, dpi)
    except NavTunerError as exc:
        _fail(exc)


def _render(overrides, out: Path, dpi: int) -> None:
    _check_writable(out)
    world = _build(overrides)
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    xmin, ymin, xmax, ymax = world.bounds
    height = 7.0
    width = height * (xmax - xmin) / (ymax - ymin) + 3.0
    fig, ax = plt.subplots(figsize=(width, height))
    try:
        draw_world(world, ax)
        fig.tight_layout()
        buf = io.BytesIO()
        fig.savefig(buf, format="png", dpi=dpi)
    finally:
        plt.close(fig)
    target = out.expanduser()
    try:  # whole or not at all: an interrupt leaves no half-written picture
        atomic.write_bytes(target, buf.getvalue())
    except OSError as exc:
        raise NavTunerError(f"cannot write {out}: {exc.strerror or exc}") from None
    typer.echo(f"wrote {out} ({world.name}, {world.placed} of {world.requested} obstacles placed)")


@app.command("info")
def info(
    overrides: OverridesArg = None,
    as_json: Annotated[bool, typer.Option("--json", help="Print the whole world as JSON.")] = False,
) -> None:
    """Print a world's counts, sizes and BARN difficulty metrics (or, with --json, the
    whole world with a `difficulty` object).

    Difficulty (Perille et al. 2020), along the reference path on the true map:
    distance_closest_obstacle [m], mean distance to the nearest obstacle;
    average_visibility [m], mean ray length over 360 deg (capped at 5.5 m);
    dispersion [-], open/blocked alternations of 3 m rays around a point;
    characteristic_dimension [m], narrowest line through a point between
    obstacles; tortuosity [-], path length over start-goal distance. NaN (JSON
    null) when the goal cannot be reached.
    """
    from navtuner_cli.commands import resumable
    from navtuner_cli.experiment.episode import world_difficulty

    try:
        with resumable("nothing was written; `{command}` builds the world again"):
            world, spec = _build(overrides, with_spec=True)
            difficulty = world_difficulty(spec, world)
    except NavTunerError as exc:
        _fail(exc)
    if as_json:
        out = world.to_dict()
        out["difficulty"] = {k: (v if math.isfinite(v) else None) for k, v in difficulty.items()}
        typer.echo(json.dumps(out))
        return
    xmin, ymin, xmax, ymax = world.bounds
    if world.placement == "uniform":
        dens = f"{world.rho:g} m"
    elif world.rho_regions is None:
        dens = "none (the world's own obstacles)"
    else:
        dens = "per region " + ", ".join(f"{v:g}" for v in world.rho_regions.ravel())
    if world.index is not None:
        head = f" (index {world.index})"
    else:
        head = f" (layout {world.layout})" if world.name == "maze" else ""
    lines = [
        f"world      {world.name}{head}",
        f"seed       {world.seed}",
        f"size       {xmax - xmin:g} m x {ymax - ymin:g} m, bounds [{xmin:g}, {ymin:g}, {xmax:g}, {ymax:g}]",
        f"walls      {len(world.walls)} rectangles (known map)",
        f"holes      {len(world.holes)} wall blocks missing in reality",
        f"obstacles  {world.placed} placed of {world.requested} requested ({world.placement})",
        f"rho        {dens}",
        f"start      x {world.start[0]:.2f} m, y {world.start[1]:.2f} m, yaw {world.start[2]:.2f} rad",
        f"goal       x {world.goal[0]:.2f} m, y {world.goal[1]:.2f} m",
    ]
    if world.reference is not None:
        from navtuner_cli.worlds.barn import path_length

        lines.append(
            f"reference  the world's own path, {len(world.reference)} points, "
            f"{path_length(world.reference):.2f} m"
        )
    lines.append(
        "difficulty "
        + ", ".join(
            f"{label} {difficulty[k]:.2f}{unit}" for k, (label, unit) in _DIFFICULTY_TEXT.items()
        )
    )
    types: dict[str, int] = {}
    for o in world.obstacles:
        types[o.type] = types.get(o.type, 0) + 1
    if types:
        lines.append("types      " + ", ".join(f"{t} {n}" for t, n in sorted(types.items())))
    typer.echo("\n".join(lines))


def register(root: typer.Typer) -> None:
    root.add_typer(app, name="world")
