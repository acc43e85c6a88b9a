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


def test_fields_added_later_leave_the_key_while_absent_and_enter_it_when_set():
    # tuner.supervised.patience / min_delta came after ledgers were keyed: at their
    # "absent" values (null, 0) the key is the one from before they existed ...
    assert load_spec(["seed=7", "tuner.supervised.patience=null"]).key() == DEFAULT_SEED_7_KEY
    assert load_spec(["seed=7", "tuner.supervised.min_delta=0"]).key() == DEFAULT_SEED_7_KEY
    spec = _hand_built()
    assert spec.tuner.supervised.patience is None
    # ... and set, they make another episode.
    patient = load_spec(["seed=7", "tuner.supervised.patience=10"])
    assert patient.key() != DEFAULT_SEED_7_KEY
    assert EpisodeSpec.from_dict(patient.to_dict()).key() == patient.key()
    delta = load_spec(["seed=7", "tuner.supervised.min_delta=0.001"]).key()
    assert delta not in (DEFAULT_SEED_7_KEY, patient.key())
    # to_dict keeps every field: only the key leaves them out
    assert patient.to_dict()["tuner"]["supervised"]["patience"] == 10
    assert spec.to_dict()["tuner"]["supervised"]["patience"] is None


def test_a_sweep_config_hash_leaves_out_the_absent_added_fields():
    from navtuner_cli.config import compose
    from navtuner_cli.experiment.sweep import config_hash

    base = config_hash(compose([]))
    assert config_hash(compose(["tuner.supervised.patience=null"])) == base
    assert config_hash(compose(["tuner.supervised.patience=10"])) != base
