"""The static_best.json format: the best fixed parameters found per search cell.

`navtuner tune-static` writes it (navtuner_cli.pipelines.static_search); the
`static` tuner reads it (navtuner_cli.tuners.static). One file holds one entry
per study: the world and obstacle condition it was searched in, the chosen
parameters (the searched ones; the others stay at the planner's values), the
objective, the trial count and the seeds used.

An episode uses the entry of its world whose condition it meets: the same
obstacle placement, the same spacing rho for uniform placement and, for
per-level entries, the same obstacle fraction. Per-world entries hold for
every fraction of their world. An episode no entry fits is an error, not a
silent fall-back to the defaults.
"""

from __future__ import annotations

import math
from pathlib import Path

from navtuner_cli import params as P
from navtuner_cli.errors import NavTunerError
from navtuner_cli.policy import jsonfile
from navtuner_cli.runfolder import STATIC_BEST_FILE as FILENAME  # noqa: F401 - re-exported

FORMAT = "navtuner-static-best/1"
PER = ("level", "world")
_TOL = 1e-6


def fraction_of(obstacles, world) -> float:
    """The obstacle quantity of an episode as a fraction of its world's maximum."""
    count = getattr(obstacles, "count", None)
    if count is not None:
        top = int(getattr(world, "max_obstacles", 0) or 0)
        return float(count) / top if top else math.nan
    return float(obstacles.fraction)


def condition_text(entry: dict) -> str:
    """'maze, uniform rho 0.75 m, 100 %' or 'maze, nonuniform, all levels'."""
    parts = [entry["world"], entry["placement"]]
    if entry["placement"] == "uniform":
        parts[-1] += f" rho {entry['rho']:g} m"
    if entry["per"] == "level":
        parts.append(", ".join(f"{100 * f:g} %" for f in entry["fractions"]))
    else:
        parts.append("all levels")
    return ", ".join(parts)


def matches(entry: dict, spec) -> bool:
    """Whether `entry` is the setting for the episode `spec` (an EpisodeSpec). A world
    with no random obstacles (max_obstacles 0: BARN's cylinders are the world's own) is
    the same at every level and spacing, so there the world alone decides."""
    if spec.world.name != entry["world"]:
        return False
    if int(getattr(spec.world, "max_obstacles", 0) or 0) == 0:
        return True
    if spec.obstacles.placement != entry["placement"]:
        return False
    if entry["placement"] == "uniform" and abs(float(spec.obstacles.rho) - entry["rho"]) > _TOL:
        return False
    if entry["per"] == "world":
        return True
    frac = fraction_of(spec.obstacles, spec.world)
    return any(abs(frac - f) <= _TOL for f in entry["fractions"])


def select(table: dict, spec, source: str = FILENAME) -> dict:
    """The entry of `table` for the episode `spec`; NavTunerError when none fits."""
    for entry in table["entries"]:
        if matches(entry, spec):
            return entry
    frac = fraction_of(spec.obstacles, spec.world)
    here = {
        "world": spec.world.name,
        "placement": spec.obstacles.placement,
        "rho": float(spec.obstacles.rho),
        "per": "level",
        "fractions": [frac],
    }
    held = "; ".join(condition_text(e) for e in table["entries"])
    raise NavTunerError(
        f"{source} has no static setting for {condition_text(here)} (it holds: {held}); "
        "run `navtuner tune-static` for this condition or choose another file"
    )


def validate(table, source: str = FILENAME) -> dict:
    """`table` checked field by field; NavTunerError naming the first bad one."""

    def bad(why: str):
        raise NavTunerError(f"{source} is not a valid static_best.json: {why}")

    if not isinstance(table, dict) or table.get("format") != FORMAT:
        bad(f"format is not {FORMAT!r}")
    entries = table.get("entries")
    if not isinstance(entries, list) or not entries:
        bad("no entries")
    for i, e in enumerate(entries):
        if not isinstance(e, dict):
            bad(f"entry {i} is not an object")
        for k in ("world", "placement", "per", "params", "fractions", "objective", "seeds"):
            if k not in e:
                bad(f"entry {i} has no {k!r}")
        if e["per"] not in PER:
            bad(f"entry {i}: per must be one of {list(PER)}")
        if e["placement"] == "uniform" and not isinstance(e.get("rho"), int | float):
            bad(f"entry {i}: uniform placement without rho")
        if not isinstance(e["params"], dict) or not e["params"]:
            bad(f"entry {i}: params must name at least one parameter")
        try:
            for name, value in e["params"].items():
                P.bin_index(name, value)
        except NavTunerError as exc:
            bad(f"entry {i}: {exc}")
        if not isinstance(e["fractions"], list) or not e["fractions"]:
            bad(f"entry {i}: fractions must be a non-empty list")
    return table


def read(path: Path | str) -> dict:
    return jsonfile.read(path, "static_best.json", validate)


def write(path: Path | str, table: dict) -> Path:
    """Write atomically: a reader never sees half a file."""
    return jsonfile.write(path, table, validate)
