"""`navtuner train`: train model-backed tuners (supervised, dqn)."""

from __future__ import annotations

import importlib

import typer

app = typer.Typer(
    name="train",
    help="Train a model-backed tuner: supervised classifiers/regressors or a branching DQN.",
    no_args_is_help=True,
)

# Each module defines `register(app)` adding one `navtuner train <name>` command.
TRAINERS = ("train_supervised", "train_dqn")


def register(root: typer.Typer) -> None:
    for name in TRAINERS:
        importlib.import_module(f"navtuner_cli.commands.{name}").register(app)
    root.add_typer(app, name="train")
