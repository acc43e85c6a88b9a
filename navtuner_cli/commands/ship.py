"""`navtuner ship`: add a trained tuner file to the files shipped with the package."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Annotated

import typer

from navtuner_cli.errors import NavTunerError


def register(app: typer.Typer) -> None:
    app.command("ship")(ship)


def _held_out(items: list[str]) -> dict:
    out = {}
    for item in items:
        key, sep, value = item.partition("=")
        if not sep or not key.strip():
            raise NavTunerError(f"--held-out wants KEY=VALUE, got {item!r}")
        try:
            out[key.strip()] = json.loads(value)
        except ValueError:
            out[key.strip()] = value
    return out


def ship(
    run_dir: Annotated[
        Path | None,
        typer.Argument(
            help="Run or study folder holding the trained file (or the file itself); "
            "omit with --check."
        ),
    ] = None,
    preset: Annotated[
        str | None, typer.Option(help="Tuner preset the file is for, e.g. dqn_7d, oracle.")
    ] = None,
    trained_by: Annotated[
        str,
        typer.Option(
            help="What trained it (default, in a study folder: navtuner reproduce --scale S)."
        ),
    ] = "",
    seed: Annotated[
        list[int] | None,
        typer.Option(
            help="A training seed (repeatable; default: the seed the model records, else "
            "its preset's training seed; a values file needs them given)."
        ),
    ] = None,
    commit: Annotated[
        str, typer.Option(
            help="Code commit that trained it (default: the study's record of the unit "
            "that made it, else this checkout's HEAD)."
        )
    ] = "",
    held_out: Annotated[
        list[str] | None,
        typer.Option(help="KEY=VALUE held-out result (repeatable), e.g. --held-out sr=0.82."),
    ] = None,
    best_of: Annotated[
        list[str] | None,
        typer.Option(
            "--best-of",
            help="Another training of the same DQN tuner (repeatable), e.g. --best-of dqn_7d_s1 "
            "--best-of dqn_7d_s2: the one shipped as --preset is the training with the best "
            "final greedy snapshot (SR on the held-out training-distribution seeds, then SPL).",
        ),
    ] = None,
    check: Annotated[
        bool,
        typer.Option("--check", help="Only verify every shipped file against the manifest."),
    ] = False,
) -> None:
    """Copy a trained model (weights only) or values file into navtuner_cli/shipped/."""
    from navtuner_cli.policy import shipped

    if check:
        entries = shipped.check()
        typer.echo(f"{shipped.ROOT}: {len(entries)} shipped files, all match the manifest")
        return
    if run_dir is None or not preset:
        raise NavTunerError("give RUN_DIR and --preset (or --check)")
    from navtuner_cli.pipelines.shipping import ship as ship_file

    entry, src = ship_file(
        run_dir,
        preset,
        trained_by=trained_by,
        seeds=seed or [],
        commit=commit,
        held_out=_held_out(held_out or []),
        best_of=best_of or [],
    )
    typer.echo(
        f"shipped {src} as {entry.file()} ({entry.provenance()}; sha256 {entry.sha256[:12]})"
    )
