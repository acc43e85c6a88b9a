"""`navtuner train dqn`: branching Double-DQN training of a dqn tuner preset."""

from __future__ import annotations

from typing import Annotated

import typer

from navtuner_cli.commands import complete_override


def register(app: typer.Typer) -> None:
    app.command("dqn")(dqn)


def dqn(
    overrides: Annotated[
        list[str] | None,
        typer.Argument(
            help="Hydra overrides, e.g. tuner=dqn_7d tuner.dqn.rollouts=100 tuner.dqn.actors=2 seed=1",
            autocompletion=complete_override,
        ),
    ] = None,
    name: Annotated[
        str | None,
        typer.Option(help="Training name: writes runs/<name>/models/<tuner.name>/ (default train_<tuner.name>)."),
    ] = None,
    force: Annotated[
        bool, typer.Option("--force", help="Discard a checkpoint of another config and start over.")
    ] = False,
    quiet: Annotated[bool, typer.Option("--quiet", "-q", help="No progress bar.")] = False,
    evaluate: Annotated[
        bool,
        typer.Option(
            "--eval/--no-eval",
            help="After training, run the greedy snapshots and the fixed reference on the "
            "held-out episodes (eval_log.csv, greedy_curve.png).",
        ),
    ] = True,
) -> None:
    """Train a DQN tuner in the training maze (BARN: world=barn tuner=dqn_7d_barn); resumes if killed."""
    from navtuner_cli.commands import resumable, tuner_note
    from navtuner_cli.pipelines.dqn_training import prepare, train_with_progress

    overrides = list(overrides or [])
    if not any(o.split("=", 1)[0].lstrip("+~") == "tuner" for o in overrides):
        overrides.insert(0, "tuner=dqn_2d_scratch")
    setup = prepare(overrides, name=name, note=tuner_note())
    every = setup.spec.tuner.dqn.checkpoint_every
    resume = f"`{{command}}` resumes from the last checkpoint (one every {every} rollouts)"
    with resumable(resume):
        result = train_with_progress(setup, force=force, quiet=quiet)
    resumed = f", resumed at {result.resumed_from}" if result.resumed_from else ""
    typer.echo(
        f"trained {setup.spec.tuner.name}: {result.rollouts} rollouts{resumed} in "
        f"{result.wall_time:.1f} s; SR (last {min(50, result.rollouts)}) {result.sr_window:.2f}, "
        f"epsilon {result.epsilon:.3f}; model {result.model_path}"
    )
    if evaluate and setup.spec.tuner.dqn.eval_every > 0:
        from navtuner_cli.pipelines.greedy_evaluation import evaluate as greedy_evaluate

        ev = greedy_evaluate(setup, quiet=quiet)
        dv = next((r for r in ev.reference if int(r["dv"])), None)
        best = next((r for r in ev.reference if int(r["best"])), None)
        curve = ", ".join(f"{r['rollout']}: {float(r['sr']):.0%}" for r in ev.rows if r["sr"])
        typer.echo(f"greedy SR on {setup.spec.tuner.dqn.eval_episodes} held-out episodes: {curve}")
        if dv is not None and best is not None:
            typer.echo(
                f"reference: DV {float(dv['sr']):.0%}, best fixed {best['config']} "
                f"{float(best['sr']):.0%}; {ev.log_path}"
            )

