"""`navtuner reproduce`: the whole study (collect, train, evaluate, report), staged and resumable."""

from __future__ import annotations

import json
from enum import Enum
from pathlib import Path
from typing import Annotated

import typer

from navtuner_cli.commands import complete_override
from navtuner_cli.errors import NavTunerError
from navtuner_cli.vocab import SCALES

# --scale's choices, listed in --help and checked before anything runs.
Scale = Enum("Scale", {s: s for s in SCALES}, type=str)


def register(app: typer.Typer) -> None:
    app.command(
        "reproduce",
        context_settings={"allow_extra_args": False, "ignore_unknown_options": True},
    )(reproduce)


def reproduce(
    overrides: Annotated[
        list[str] | None,
        typer.Argument(
            help="Hydra overrides every stage shares, e.g. executor.n_jobs=2 or "
            "executor=dask executor.address=tcp://HOST:8786 (the stages' own settings "
            "come from conf/reproduce/<scale>.yaml).",
            autocompletion=complete_override,
        ),
    ] = None,
    scale: Annotated[
        Scale,
        typer.Option(
            "--scale",
            "-s",
            help="smoke (minutes, checks every stage), quick (under an hour on 2 cores) or "
            "paper (the paper's training counts, >= 200 / 50 paired seeds per cell).",
        ),
    ] = Scale.smoke,  # fmt: skip
    out: Annotated[
        Path | None,
        typer.Option(
            "--out", "-o", help="Study folder (default: <paths.runs_dir>/reproduce_<scale>)."
        ),
    ] = None,
    plan_only: Annotated[
        bool,
        typer.Option("--plan", help="Run nothing; print what the scale would do and how long."),
    ] = False,
    as_json: Annotated[bool, typer.Option("--json", help="With --plan: one JSON object.")] = False,
    tuners: Annotated[
        list[str] | None,
        typer.Option(
            "--tuner",
            "-t",
            help="Add a tuner preset to the evaluation (repeatable), e.g. static (it reads "
            "the newest static_best.json under paths.runs_dir; the study keeps a copy in "
            "<out>/inputs/<name>/).",
        ),
    ] = None,
    only: Annotated[
        list[str] | None,
        typer.Option(
            "--only",
            help="Run (or plan) only these units or stages, comma-separated or repeated, e.g. "
            "collect,dqn/dqn_7d; the earlier stages they need must be done or named too.",
        ),
    ] = None,
    workers: Annotated[
        str, typer.Option("--workers", help="Cluster sizes the plan projects, comma-separated.")
    ] = "4,8,16,32",
    archive: Annotated[
        Path | None,
        typer.Option(
            "--archive",
            help="Keep each finished unit's small outputs here (reproduce.json, weights, "
            "values files, episode tables, the report; no samples or replay buffers), and "
            "fill a study folder not begun yet from it: a fresh checkout goes on from there.",
        ),
    ] = None,
    quiet: Annotated[
        bool, typer.Option("--quiet", "-q", help="No progress bars; one line per unit.")
    ] = False,
) -> None:
    """Reproduce the study: collect, train the supervised and DQN tuners, find the
    fixed baselines, evaluate every tuner on the same held-out seeds in every world
    and level, report.

    Each finished unit is recorded in <out>/reproduce.json and skipped on rerun; an
    interrupted one resumes from its own checkpoints. With --archive, each unit's
    small outputs are kept where a fresh checkout goes on from them.
    """
    from navtuner_cli.commands import recorded_command, resumable
    from navtuner_cli.pipelines import study as R

    scale = Scale(scale).value  # the plain name, as the study records it
    try:
        sizes = tuple(int(x) for x in workers.split(",") if x.strip())
        if not sizes or min(sizes) < 1:
            raise ValueError
    except ValueError:
        raise NavTunerError(
            f"--workers takes positive integers, comma-separated, got {workers!r}"
        ) from None
    if as_json and not plan_only:
        raise NavTunerError("--json goes with --plan")
    study = R.plan(scale, out, list(overrides or []), list(tuners or []))
    picked = [x.strip() for item in only or [] for x in item.split(",") if x.strip()]
    if plan_only:
        study = R.select(study, picked, R.read_state(study.out))
        proj = R.projection(study, sizes)
        typer.echo(json.dumps(proj, indent=1) if as_json else R.format_plan(proj, study))
        return
    study = R.select(study, picked, R.check_resumable(study))
    flags = [f"--scale={scale}", *([f"--out={out}"] if out is not None else [])]
    flags += [f"--tuner={t}" for t in tuners or []] + [("--quiet", quiet)]
    flags += [f"--only={','.join(picked)}"] if picked else []
    flags += [f"--archive={archive}"] if archive is not None else []
    command = recorded_command("reproduce", flags, overrides or [])
    with resumable(
        f"finished units are recorded in {study.out / R.STATE_FILE}; `{{command}}` goes on "
        "from the unit that was running"
    ):
        results = R.run(study, quiet=quiet, say=lambda s: typer.echo(s, err=True), command=command,
                        archive=archive)
    ran = [r for r in results if not r.skipped]
    wall = sum(r.wall_s for r in ran)
    typer.echo(
        f"reproduce {scale}: {len(ran)} units run, {len(results) - len(ran)} done before, "
        f"{wall:.0f} s; report {study.out / 'report' / 'index.md'}"
    )
