"""`navtuner replay`: animate any recorded episode of a run, rebuilt from its spec.

The ledger keeps each episode's full spec, and the same spec gives the same
episode, so nothing beyond the ledger is needed: the episode is simulated again
with animation frames recorded, and its ending is checked against the record.
"""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer

from navtuner_cli.commands import _animate as anim
from navtuner_cli.errors import NavTunerError
from navtuner_cli.runfolder import REPLAY_DIR  # noqa: F401 - re-exported


def register(app: typer.Typer) -> None:
    app.command("replay")(replay)


def replay(
    run_dir: Annotated[Path, typer.Argument(help="A run directory (runs/NAME) holding a ledger.")],
    seed: Annotated[int, typer.Option(help="The episode's seed.")],
    out: Annotated[
        Path | None,
        typer.Option(
            help="Animation file (.gif, or .mp4 with ffmpeg); default "
            "RUN_DIR/replays/seed<S>_<key>.gif."
        ),
    ] = None,
    where: Annotated[
        list[str] | None,
        typer.Option(
            help="KEY=VALUE: keep episodes whose sweep axis KEY has VALUE (repeatable), "
            "e.g. --where world=maze --where obstacles.fraction=1.0.",
        ),
    ] = None,
    every: anim.EveryOpt = 1,
    fps: anim.FpsOpt = 10.0,
    zoom: anim.ZoomOpt = 0.0,
    dpi: anim.DpiOpt = 80,
    quiet: anim.QuietOpt = False,
) -> None:
    """Re-run one recorded episode of a sweep from its spec and write its animation."""
    from navtuner_cli.commands import tuner_note
    from navtuner_cli.config import with_tuner_files
    from navtuner_cli.experiment.episode import simulate
    from navtuner_cli.spec import EpisodeSpec

    anim.check_animation(None, every, fps, dpi, zoom)
    record = find_record(run_dir, seed, parse_where(where or []))
    if out is None:
        out = Path(run_dir) / REPLAY_DIR / f"seed{seed}_{record['key'][:8]}.gif"
        out.parent.mkdir(parents=True, exist_ok=True)
    anim.check_animation(out, every, fps, dpi, zoom)
    try:
        spec = EpisodeSpec.from_dict(record["spec"])
    except (TypeError, ValueError, KeyError) as exc:
        raise NavTunerError(f"cannot rebuild the episode from its recorded spec: {exc}") from None
    spec = with_tuner_files(spec, Path(run_dir).resolve().parent, note=tuner_note())
    axes = ", ".join(f"{k}={v}" for k, v in sorted(record["axes"].items()) if k != "seed")
    typer.echo(f"replaying {record['key'][:8]} ({axes or 'no axes'}, seed {seed})")
    episode = simulate(spec, frame_every=every)
    r, old = episode.result, record.get("result") or {}
    if old and (
        r.outcome != old.get("outcome") or abs(r.time - float(old.get("time", r.time))) > 1e-6
    ):
        typer.echo(
            f"warning: the replay ended differently from the record ({r.outcome} at {r.time:.1f} s; "
            f"recorded {old.get('outcome')} at {float(old.get('time', float('nan'))):.1f} s): "
            "the code has changed since the run",
            err=True,
        )
    else:
        typer.echo(f"{r.outcome} at {r.time:.1f} s, as recorded")
    anim.write_animation(episode, spec, out, every=every, fps=fps, zoom=zoom, dpi=dpi, quiet=quiet)


def parse_where(items: list[str]) -> dict[str, str]:
    out = {}
    for item in items:
        key, sep, value = item.partition("=")
        if not sep or not key.strip():
            raise NavTunerError(f"--where wants KEY=VALUE, got {item!r}")
        out[key.strip()] = value.strip()
    return out


def _same(recorded, wanted: str) -> bool:
    if str(recorded) == wanted:
        return True
    try:
        return float(recorded) == float(wanted)
    except (TypeError, ValueError):
        return False


def find_record(run_dir: Path, seed: int, where: dict[str, str]) -> dict:
    """The one finished episode of `run_dir` with this seed and axis values; a
    NavTunerError naming the choices when there is none or several."""
    from analysis.loading import find_ledgers
    from navtuner_cli.experiment.ledger import LEDGER_NAME, Ledger

    found, seeds = [], set()
    for path in find_ledgers(run_dir):
        if path.name != LEDGER_NAME:  # an archived table keeps no spec to replay
            continue
        with Ledger(path, create=False) as ledger:
            for rec in ledger.records():
                if rec["status"] != "done":
                    continue
                s = int(rec["spec"].get("seed", -1))
                seeds.add(s)
                axes = rec["axes"]
                if s == seed and all(k in axes and _same(axes[k], v) for k, v in where.items()):
                    found.append(rec)
    if not found:
        have = f"seeds {min(seeds)}-{max(seeds)}" if seeds else "no finished episodes"
        extra = f" and {' '.join(f'{k}={v}' for k, v in where.items())}" if where else ""
        raise NavTunerError(f"no finished episode with seed {seed}{extra} in {run_dir} ({have})")
    if len(found) > 1:
        shown = "; ".join(
            " ".join(f"{k}={v}" for k, v in sorted(r["axes"].items()) if k != "seed")
            for r in found[:4]
        )
        more = f"; and {len(found) - 4} more" if len(found) > 4 else ""
        raise NavTunerError(
            f"seed {seed} matches {len(found)} episodes of {run_dir} ({shown}{more}); "
            "pick one with --where KEY=VALUE"
        )
    return found[0]
