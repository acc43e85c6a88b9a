"""A tuner's modes: which parameter settings its policy holds, and for how long.

A learned tuner acts every tuner period and may switch settings within an
episode; what it mostly does is read from the parameter traces its episodes
recorded (`EpisodeResult.param_trace`: the setting applied at t = 0 and after each
call). Each entry holds from its time to the next entry's, the last one to the
episode's end, so a setting's share is the fraction of driven time it held.
The dominant setting is a fixed-tuner candidate: hold it for the whole episode
and see whether the policy's switching adds anything to it.
"""

from __future__ import annotations

from collections import defaultdict
from collections.abc import Iterable, Sequence
from dataclasses import dataclass

from navtuner_cli import params as P


@dataclass(frozen=True)
class Mode:
    setting: tuple[float, ...]  # one value per name of `names`, in order
    share: float  # fraction of the driven time it held, over all episodes
    seconds: float  # total time it held [s]
    episodes: int  # episodes in which it was held at all


def held_times(trace: Sequence[dict], end: float, names: Sequence[str]) -> dict[tuple, float]:
    """Seconds each setting of `trace` held in one episode that ended at `end` [s]."""
    out: dict[tuple, float] = defaultdict(float)
    for i, entry in enumerate(trace):
        t0 = float(entry["t"])
        t1 = float(trace[i + 1]["t"]) if i + 1 < len(trace) else max(float(end), t0)
        setting = tuple(float(entry[n]) for n in names)
        out[setting] += max(0.0, t1 - t0)
    return dict(out)


def modes(results: Iterable[dict], names: Sequence[str] = P.NAMES) -> list[Mode]:
    """Every setting held in `results` (episode result dicts with `param_trace` and
    `time`), most held first; ties by setting, so the order is deterministic."""
    seconds: dict[tuple, float] = defaultdict(float)
    episodes: dict[tuple, int] = defaultdict(int)
    for r in results:
        trace = r.get("param_trace") or []
        for setting, s in held_times(trace, float(r.get("time", 0.0)), names).items():
            seconds[setting] += s
            episodes[setting] += 1
    total = sum(seconds.values())
    ranked = sorted(seconds, key=lambda k: (-seconds[k], k))
    return [
        Mode(k, seconds[k] / total if total > 0 else 0.0, seconds[k], episodes[k]) for k in ranked
    ]


def as_params(mode: Mode, names: Sequence[str] = P.NAMES) -> dict[str, float | int]:
    """The setting as tuner.params values (validated against the parameter bins)."""
    values = dict(zip(names, mode.setting, strict=True))
    checked = P.from_mapping(values)
    return {n: getattr(checked, n) for n in names}
