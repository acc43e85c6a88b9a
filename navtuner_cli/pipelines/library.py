"""Building a library of complementary fixed settings from finished runs (the job
behind `navtuner library build`; the rule is analysis.library's, the file format
navtuner_cli.policy.library's)."""

from __future__ import annotations

from pathlib import Path

from navtuner_cli.errors import NavTunerError
from navtuner_cli.policy import library as lib


def build(runs: list[Path], k: int, min_gain: float, out: Path | None = None) -> tuple[dict, Path | None]:
    """The library chosen from the fixed-tuner episodes of `runs`, written to `out`
    when given; NavTunerError when the runs cannot support one."""
    from analysis import library, loading

    missing = [str(r) for r in runs if not Path(r).exists()]
    if missing:
        raise NavTunerError(f"no run folder {missing[0]}")
    df = loading.load(runs)
    try:
        table = library.build(df, k=k, min_gain=min_gain)
    except ValueError as exc:
        raise NavTunerError(f"cannot build a library from {', '.join(map(str, runs))}: {exc}") from None
    table["runs"] = [str(r) for r in runs]
    lib.validate(table, "the library built")
    path = lib.write(out, table) if out is not None else None
    return table, path
