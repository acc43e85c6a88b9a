"""`navtuner library`: build a library of complementary fixed settings from runs on
shared problems, and show one (the job: navtuner_cli.pipelines.library)."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer

library_app = typer.Typer(
    help="A library of strong, complementary fixed settings for the chooser tuners.",
    no_args_is_help=True,
)


def _print(table: dict) -> None:
    from navtuner_cli import params as P

    typer.echo(
        f"{len(table['members'])} members on {table['problems']} problems "
        f"({'; '.join(table['cells'])}; seeds {table['seeds'][0]}-{table['seeds'][1]}): "
        f"best single {100 * table['members'][0]['sr']:.1f} %, best-of-{len(table['members'])} "
        f"{100 * table['best_of_k']:.1f} %, best of all {len(table['candidates'])} candidates "
        f"{100 * table['best_of_all']:.1f} %"
    )
    for i, m in enumerate(table["members"]):
        cells = ", ".join(f"{100 * v:.1f}" for v in m.get("sr_cells", {}).values())
        typer.echo(
            f"  {i} {m['name']}: SR {100 * m['sr']:.1f} % ({cells}), adds {m['adds']}, "
            f"coverage {100 * m['coverage']:.1f} %"
        )
        typer.echo(f"      {P.params_text(m['params'])}")


@library_app.command("build", no_args_is_help=True)
def build(
    runs: Annotated[
        list[Path],
        typer.Argument(
            help="Run folders (sweeps) of fixed settings on the same problems, e.g. "
            "runs/family_train_*.",
            show_default=False,
        ),
    ],
    out: Annotated[Path, typer.Option("--out", "-o", help="Write library.json here.")] = Path(
        "runs/library/library.json"
    ),
    k: Annotated[int, typer.Option("--k", "-k", min=1, help="Most members.")] = 4,
    min_gain: Annotated[
        float,
        typer.Option(
            "--min-gain",
            min=0.0,
            max=1.0,
            help="Stop when the best next member adds less than this share of the problems.",
        ),
    ] = 0.01,
) -> None:
    """Choose up to K complementary settings (greedy: the best single first, then the
    one that solves most problems the others fail) and write library.json."""
    from navtuner_cli.pipelines.library import build as build_library

    table, path = build_library(runs, k, min_gain, out)
    _print(table)
    typer.echo(f"wrote {path}")


@library_app.command("show", no_args_is_help=True)
def show(
    path: Annotated[Path, typer.Argument(help="A library.json.", show_default=False)],
) -> None:
    """Print a library: its members, their success rates per cell and coverage."""
    from navtuner_cli.policy import library as lib

    _print(lib.read(path))


@library_app.command("train-chooser", no_args_is_help=True)
def train_chooser(
    library: Annotated[
        Path, typer.Argument(help="The library.json to choose among.", show_default=False)
    ],
    name: Annotated[
        str, typer.Option("--name", help="Preset name of the chooser (tuner.name).")
    ] = "chooser",
    seed: Annotated[
        int, typer.Option("--seed", help="Training seed: validation split and initial weights.")
    ] = 0,
    out: Annotated[
        Path | None,
        typer.Option("--out", "-o", help="Training folder (default: runs/train_<name>)."),
    ] = None,
    runs: Annotated[
        list[Path] | None,
        typer.Option(
            "--runs", help="The members' run folders (default: those the library was built from)."
        ),
    ] = None,
    arch: Annotated[str, typer.Option(help="Network: linear, mlp or cnn.")] = "mlp",
    margin: Annotated[
        float,
        typer.Option(
            min=0.0, max=1.0,
            help="Leave member 0 only for a member whose success estimate is this much higher.",
        ),
    ] = 0.0,
    epochs: Annotated[int, typer.Option(min=1, help="Most epochs.")] = 300,
    patience: Annotated[
        int, typer.Option(min=1, help="Stop after this many epochs without a validation gain.")
    ] = 30,
) -> None:
    """Train a per-episode chooser: from the first egocircle (t = 2 s), which library
    member to hold; on the problems the library was built on."""
    from navtuner_cli.commands import resumable
    from navtuner_cli.config import check_name
    from navtuner_cli.errors import NavTunerError
    from navtuner_cli.learn.chooser import ChooserSettings
    from navtuner_cli.pipelines.chooser_training import metrics_text, train
    from navtuner_cli.vocab import ARCHS

    check_name("preset name", name)
    if arch not in ARCHS:
        raise NavTunerError(f"unknown --arch {arch!r}; choose one of {list(ARCHS)}")
    out = out or Path("runs") / f"train_{name}"
    settings = ChooserSettings(arch=arch, margin=margin, epochs=epochs, patience=patience)
    with resumable("nothing was written; `{command}` trains again"):
        metrics = train(library, name, seed, out, settings, runs)
    typer.echo(f"{name} (training seed {seed}): {metrics_text(metrics)}")
    typer.echo(f"wrote {out / 'models' / name / 'model.pt'}")


def register(app: typer.Typer) -> None:
    app.add_typer(library_app, name="library")
