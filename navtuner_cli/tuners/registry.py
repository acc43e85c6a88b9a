"""Tuner construction by kind: `make_tuner(spec)`.

Presets (conf/tuner/*.yaml: oracle, classifier_mlp, dqn_7d, ...) are configs
over a handful of kinds; this module maps a kind to the class that implements
it. Factories import their modules lazily, so building a fixed tuner never
loads torch. Registering a kind twice is refused: two implementations behind
one name would make results ambiguous.
"""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path

from navtuner_cli import params as P
from navtuner_cli.errors import NavTunerError
from navtuner_cli.spec import TunerSpec
from navtuner_cli.tuners.base import Tuner
from navtuner_cli.vocab import ARCHS, INITS, LIBRARY_SPACE, OBSERVATIONS  # noqa: F401 - re-exported

Factory = Callable[[TunerSpec, Path], Tuner]


_FACTORIES: dict[str, Factory] = {}


def register(kind: str, factory: Factory) -> None:
    if kind in _FACTORIES:
        raise ValueError(f"tuner kind {kind!r} is already registered")
    _FACTORIES[kind] = factory


def kinds() -> list[str]:
    return sorted(_FACTORIES)


def _fixed(spec: TunerSpec, runs_dir: Path) -> Tuner:
    from navtuner_cli.tuners.fixed import FixedTuner

    return FixedTuner(spec)


def _oracle(spec: TunerSpec, runs_dir: Path) -> Tuner:
    from navtuner_cli.tuners.oracle import OracleTuner

    return OracleTuner(spec, runs_dir)


def _static(spec: TunerSpec, runs_dir: Path) -> Tuner:
    from navtuner_cli.tuners.static import StaticTuner

    return StaticTuner(spec, runs_dir)


def _supervised(spec: TunerSpec, runs_dir: Path) -> Tuner:
    from navtuner_cli.tuners.learned import SupervisedTuner

    return SupervisedTuner(spec, runs_dir)


def _dqn(spec: TunerSpec, runs_dir: Path) -> Tuner:
    from navtuner_cli.tuners.learned import DQNTuner

    return DQNTuner(spec, runs_dir)


def _chooser(spec: TunerSpec, runs_dir: Path) -> Tuner:
    from navtuner_cli.tuners.chooser import ChooserTuner

    return ChooserTuner(spec, runs_dir)


register("fixed", _fixed)
register("oracle", _oracle)
register("static", _static)
register("classifier", _supervised)
register("regressor", _supervised)
register("dqn", _dqn)
register("chooser", _chooser)


def check_spec(spec: TunerSpec) -> TunerSpec:
    """Refuse unknown choices in a tuner config, one line each."""
    if spec.kind not in _FACTORIES:
        raise NavTunerError(f"unknown tuner kind {spec.kind!r}; choose one of {kinds()}")
    for field, value, choices in (
        ("arch", spec.arch, ARCHS),
        ("init", spec.init, INITS),
        ("observation", spec.observation, OBSERVATIONS),
    ):
        if value not in choices:
            raise NavTunerError(f"unknown tuner.{field} {value!r}; choose one of {list(choices)}")
    if spec.space == LIBRARY_SPACE:
        if spec.kind != "dqn":
            raise NavTunerError(
                f"tuner.space=library is for dqn tuners (actions: library members); "
                f"tuner {spec.name} is of kind {spec.kind!r}"
            )
    else:
        P.space(spec.space)
    return spec


def make_tuner(spec: TunerSpec, runs_dir="runs") -> Tuner:
    """The tuner `spec` describes; model and best-values files are looked up
    under `runs_dir` when the spec leaves their paths empty."""
    check_spec(spec)
    return _FACTORIES[spec.kind](spec, Path(runs_dir))
