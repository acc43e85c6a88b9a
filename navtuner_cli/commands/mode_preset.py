"""`navtuner mode-preset`: a trained DQN tuner's dominant setting as a fixed-tuner preset
(the job: `navtuner_cli.pipelines.mode_preset`)."""

from __future__ import annotations

from enum import StrEnum
from pathlib import Path
from typing import Annotated

import typer


class Snapshots(StrEnum):
    last = "last"
    all = "all"


def mode_preset(
    train_dir: Annotated[
        Path,
        typer.Argument(
            help="The run folder of a `navtuner train dqn` (runs/train_<preset>), with its "
            "greedy snapshots evaluated.",
            show_default=False,
        ),
    ],
    name: Annotated[str, typer.Option("--name", help="Name of the preset (tuner.name).")] = "",
    out: Annotated[
        Path | None,
        typer.Option("--out", "-o", help="Write the preset here (a conf/tuner/<name>.yaml)."),
    ] = None,
    snapshots: Annotated[
        Snapshots,
        typer.Option(
            "--snapshots",
            help="Greedy episodes to read: those of the last snapshot, or of all snapshots.",
        ),
    ] = Snapshots.last,
    top: Annotated[int, typer.Option(help="Settings to list, most held first.", min=1)] = 5,
) -> None:
    """Print the settings a trained DQN's greedy policy holds (share of driven time) and
    write the dominant one as a fixed-tuner preset."""
    from navtuner_cli import params as P
    from navtuner_cli.commands import resumable
    from navtuner_cli.pipelines.mode_preset import derive, write

    name = name or f"{train_dir.name.removeprefix('train_')}_mode"
    with resumable("nothing was written; `{command}` reads the greedy episodes again"):
        preset = derive(train_dir, name, snapshots.value)
        if out is not None:
            write(preset, out)
    typer.echo(
        f"{name}: {preset.episodes} greedy episodes of rollouts "
        f"{', '.join(map(str, preset.rollouts))} in {train_dir}"
    )
    for m in preset.modes[:top]:
        values = P.params_text(dict(zip(P.NAMES, m.setting, strict=True)))
        typer.echo(f"  {100 * m.share:5.1f} % of the time, in {m.episodes} episodes: {values}")
    if out is not None:
        typer.echo(f"wrote {out}")


def register(app: typer.Typer) -> None:
    app.command("mode-preset", no_args_is_help=True)(mode_preset)
