"""Golden episode keys: the ledger identity of fixed specs, pinned as literals.

A ledger skips every episode whose key it already holds, so the key is what lets a
rerun resume. These literals change whenever any field of `EpisodeSpec`, any default
of the config, or the key's hashing changes: such a change re-keys every existing
ledger (a resumed sweep would run every episode again, next to the old records), so
it must be deliberate, and updating a literal here is the place to say so.
"""

from __future__ import annotations

from sweep_helpers import ledger_rows

from navtuner_cli.config import load_spec
from navtuner_cli.experiment.sweep import run_sweep
from navtuner_cli.spec import EpisodeSpec, ObstacleSpec, WorldSpec

# Re-keys every existing ledger when changed: change deliberately, never to make a test pass.
DEFAULT_SEED_7_KEY = "f0d8f6e4dc337d88883c643e08459f4c"
HAND_BUILT_KEY = "700c97a624e2c802459aac7aa64a9726"


def _hand_built() -> EpisodeSpec:
    return EpisodeSpec(
        world=WorldSpec(name="office"), obstacles=ObstacleSpec(fraction=0.5), seed=123
    )


def test_the_default_config_with_a_fixed_seed_has_its_golden_key():
    assert load_spec(["seed=7"]).key() == DEFAULT_SEED_7_KEY


def test_a_hand_built_spec_has_its_golden_key():
    spec = _hand_built()
    assert spec.key() == HAND_BUILT_KEY
    # Rebuilt from its dict, as a worker does: the same key.
    assert EpisodeSpec.from_dict(spec.to_dict()).key() == HAND_BUILT_KEY


def test_the_ledger_records_an_episode_under_its_golden_key(runs):
    report = run_sweep(
        [
            f"paths.runs_dir={runs}",
            "sweep.name=golden",
            "sweep.episode_fn=sweep_episodes:quick",
            "sweep.seeds=[7]",
            "executor.n_jobs=1",
        ],
        quiet=True,
    )
    assert (report.ran, report.errors) == (1, 0)
    assert ledger_rows(runs / "golden") == [(DEFAULT_SEED_7_KEY, "done")]
