"""`navtuner run`: one episode from Hydra overrides."""

from __future__ import annotations

import json
import os
from pathlib import Path
from typing import Annotated

import typer

from navtuner_cli.commands import complete_override
from navtuner_cli.commands._animate import (
    DpiOpt,
    EveryOpt,
    FpsOpt,
    QuietOpt,
    ZoomOpt,
    check_animation,
    write_animation,
)
from navtuner_cli.errors import NavTunerError

# Moments of the episode drawn with the local planner's gaps and candidates [s].
SNAPSHOT_TIMES = (2.0, 10.0, 25.0, 50.0)


def register(app: typer.Typer) -> None:
    app.command("run")(run)


def run(
    overrides: Annotated[
        list[str] | None,
        typer.Argument(
            help="Hydra overrides, e.g. world=maze obstacles.fraction=0.5 seed=3",
            autocompletion=complete_override,
        ),
    ] = None,
    as_json: Annotated[
        bool, typer.Option("--json", help="Print the result as one JSON object.")
    ] = False,
    plot: Annotated[
        Path | None,
        typer.Option(
            help="Draw the world, driven path, reference path, gaps and candidates to this PNG."
        ),
    ] = None,
    animate: Annotated[
        Path | None,
        typer.Option(
            help="Write a replay animation of the episode to this .gif (or .mp4 with ffmpeg)."
        ),
    ] = None,
    every: EveryOpt = 1,
    fps: FpsOpt = 10.0,
    zoom: ZoomOpt = 0.0,
    dpi: DpiOpt = 80,
    quiet: QuietOpt = False,
) -> None:
    """Run one episode and print its outcome."""
    from navtuner_cli.commands import resumable, tuner_note
    from navtuner_cli.config import load_runnable_spec
    from navtuner_cli.experiment.episode import simulate
    from navtuner_cli.experiment.kernels import compile_kernels

    # the tuner's file, named on stderr (--quiet here only drops the progress bar)
    spec = load_runnable_spec(overrides or [], note=tuner_note())
    if plot is not None:
        _check_writable(plot)
    if animate is not None:
        check_animation(animate, every, fps, dpi, zoom)
    # An episode keeps nothing on disk until it ends; the pictures come after it.
    with resumable(
        "the episode was not finished and nothing was written; `{command}` runs it again"
    ):
        # the first run after an install or an update compiles the kernels on every core
        compile_kernels(spec, workers=os.cpu_count() or 1)
        episode = simulate(
            spec,
            snapshot_times=SNAPSHOT_TIMES if plot is not None else (),
            frame_every=every if animate is not None else 0,
        )
    r = episode.result
    with resumable(
        "the episode ended but its pictures may be incomplete; `{command}` runs it again"
    ):
        if plot is not None:
            from navtuner_cli.experiment.plot import plot_episode

            plot_episode(episode, plot)
        if animate is not None:
            write_animation(
                episode, spec, animate, every=every, fps=fps, zoom=zoom, dpi=dpi, quiet=quiet
            )
    if as_json:
        out = r.to_dict()
        out.pop("path", None)
        typer.echo(json.dumps(out))
        return
    typer.echo(
        f"{r.outcome}: {r.world} seed {r.seed}, tuner {r.tuner}, {r.obstacles_placed} obstacles; "
        f"path {r.path_length:.2f} m (l_min {r.l_min:.2f} m, SPL {r.spl:.2f}), "
        f"{r.time:.1f} s sim in {r.wall_time:.2f} s wall ({r.time / max(r.wall_time, 1e-9):.0f}x), "
        f"{r.replans} replans"
    )
    if plot is not None:
        typer.echo(f"plot: {plot}")


def _check_writable(path: Path) -> None:
    parent = path.expanduser().resolve().parent
    if not parent.is_dir():
        raise NavTunerError(f"cannot write {path}: folder {parent} does not exist")
    import os

    if not os.access(parent, os.W_OK):
        raise NavTunerError(f"cannot write {path}: folder {parent} is not writable")
