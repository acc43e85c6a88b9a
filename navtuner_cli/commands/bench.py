"""`navtuner bench`: the stack's performance figures, measured in one run."""

from __future__ import annotations

import json
from typing import Annotated

import typer

from navtuner_cli.commands import complete_override


def register(app: typer.Typer) -> None:
    app.command("bench")(bench)


def bench(
    overrides: Annotated[
        list[str] | None,
        typer.Argument(
            help="Hydra overrides for every bench episode, e.g. robot=dynamic",
            autocompletion=complete_override,
        ),
    ] = None,
    episodes: Annotated[
        int,
        typer.Option(help="Maze episodes (200 obstacles, rho 1.0; DV unless overridden) to time."),
    ] = 10,
    office: Annotated[int, typer.Option(help="Office episodes for global replan timing.")] = 2,
    as_json: Annotated[bool, typer.Option("--json", help="Print one JSON object.")] = False,
) -> None:
    """Measure real-time factors, per-component cost and global replan time."""
    from rich.console import Console
    from rich.progress import Progress

    from navtuner_cli.experiment.performance import run_bench

    console = Console(stderr=True)
    with Progress(console=console, transient=True, disable=as_json) as bar:
        task = bar.add_task("benchmark episodes", total=episodes + office)
        out = run_bench(
            episodes,
            office,
            progress=lambda done, total: bar.update(task, completed=done),
            overrides=tuple(overrides or ()),
        )
    if as_json:
        typer.echo(json.dumps(out))
        return
    with_ = f" with {' '.join(out['overrides'])}" if out["overrides"] else ""
    typer.echo(
        f"full-stack real-time factor : {out['rtf_full']:8.1f} x  ({out['episodes']} maze episodes{with_}, {out['outcomes']})"
    )
    typer.echo(f"simulator floor             : {out['rtf_floor']:8.1f} x")
    typer.echo(f"full / floor                : {out['floor_ratio']:8.2f}")
    typer.echo(
        f"planners skipped            : {out['rtf_planners_free']:8.1f} x  (same paths; setup, sensing, maps, physics)"
    )
    typer.echo(
        f"bound on full / floor       : {out['floor_ratio_bound']:8.2f}  (planners at zero cost)"
    )
    typer.echo("episode wall time by component:")
    for k, v in out["breakdown"].items():
        typer.echo(f"  {k:<16} {100 * v:5.1f} %")
    typer.echo(
        f"global replan, maze        : median {out['replan_ms_median_maze']:.2f} ms, p95 {out['replan_ms_p95_maze']:.2f} ms"
    )
    typer.echo(
        f"global replan, office      : median {out['replan_ms_median_office']:.2f} ms, p95 {out['replan_ms_p95_office']:.2f} ms"
    )
