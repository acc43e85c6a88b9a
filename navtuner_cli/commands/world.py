"""`navtuner world`: build a world from overrides, print it or draw it."""

from __future__ import annotations

import io
import json
import os
from pathlib import Path
from typing import Annotated

import typer

from navtuner_cli.errors import NavTunerError
from navtuner_cli.worlds.draw import draw_world

app = typer.Typer(
    name="world",
    help="Build a world from config overrides; print it or draw it.",
    no_args_is_help=True,
)

OverridesArg = Annotated[
    list[str] | None,
    typer.Argument(
        help="Hydra overrides, e.g. world=office obstacles.fraction=0.5 seed=3",
        show_default=False,
    ),
]

def _fail(exc: NavTunerError):
    typer.echo(f"error: {exc}", err=True)
    raise typer.Exit(exc.exit_code)


def _build(overrides: list[str] | None):
    from navtuner_cli.config import load_spec
    from navtuner_cli.worlds.build import world_from_spec

    return world_from_spec(load_spec(list(overrides or [])))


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
    try:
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
        try:
            out.expanduser().write_bytes(buf.getvalue())
        except OSError as exc:
            raise NavTunerError(f"cannot write {out}: {exc.strerror or exc}") from None
    except NavTunerError as exc:
        _fail(exc)
    typer.echo(f"wrote {out} ({world.name}, {world.placed} of {world.requested} obstacles placed)")


@app.command("info")
def info(
    overrides: OverridesArg = None,
    as_json: Annotated[bool, typer.Option("--json", help="Print the whole world as JSON.")] = False,
) -> None:
    """Print a world's counts and sizes (or, with --json, the whole world)."""
    try:
        world = _build(overrides)
    except NavTunerError as exc:
        _fail(exc)
    if as_json:
        typer.echo(json.dumps(world.to_dict()))
        return
    xmin, ymin, xmax, ymax = world.bounds
    dens = (
        f"{world.rho:g} m"
        if world.placement == "uniform"
        else ("per region " + ", ".join(f"{v:g}" for v in world.rho_regions.ravel()))
    )
    lines = [
        f"world      {world.name}" + (f" (layout {world.layout})" if world.name == "maze" else ""),
        f"seed       {world.seed}",
        f"size       {xmax - xmin:g} m x {ymax - ymin:g} m, bounds [{xmin:g}, {ymin:g}, {xmax:g}, {ymax:g}]",
        f"walls      {len(world.walls)} rectangles (known map)",
        f"holes      {len(world.holes)} wall blocks missing in reality",
        f"obstacles  {world.placed} placed of {world.requested} requested ({world.placement})",
        f"rho        {dens}",
        f"start      x {world.start[0]:.2f} m, y {world.start[1]:.2f} m, yaw {world.start[2]:.2f} rad",
        f"goal       x {world.goal[0]:.2f} m, y {world.goal[1]:.2f} m",
    ]
    types: dict[str, int] = {}
    for o in world.obstacles:
        types[o.type] = types.get(o.type, 0) + 1
    if types:
        lines.append("types      " + ", ".join(f"{t} {n}" for t, n in sorted(types.items())))
    typer.echo("\n".join(lines))


def register(root: typer.Typer) -> None:
    root.add_typer(app, name="world")
