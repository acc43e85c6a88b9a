"""What a run folder holds: the one home of its file names and table columns.

Every job writes into `runs/<name>/`, and the analysis, the tuners and the
study read what other jobs wrote there; they all name those files from here, so
a reader and its writer cannot drift apart. The layout, by job:

    sweep        config.yaml  meta.json  sweep.log  ledger.sqlite  .hydra/
    collect      <parameter>/ (a sweep each)  dataset.npz  best_values.json  best_values.png
    tune-static  <study>/ (a sweep each)  optuna.sqlite  static_trials.csv  static_best.json
                 static_search.png
    train dqn    model.pt  train_state.pt  train_log.csv  train_curves.png  snapshots/
                 eval_log.csv  eval_reference.csv  greedy_curve.png
    train        models/<preset>/model.pt  models/<preset>/train_log.csv
    supervised
    reproduce    reproduce.json

The shipped tuner files (navtuner_cli/shipped/, `policy.shipped`) keep the same
names: models/<preset>/model.pt, best_values.json, static_best.json, and a
manifest.json listing each with its provenance and sha256.
"""

from __future__ import annotations

# a sweep (navtuner_cli.experiment.sweep, .ledger)
CONFIG_NAME = "config.yaml"
META_NAME = "meta.json"
LOG_NAME = "sweep.log"
HYDRA_DIR = ".hydra"
LEDGER_NAME = "ledger.sqlite"
# A ledger's episodes as flat rows (analysis.loading.episode_row), without paths or
# parameter traces: what an archived study keeps of a ledger (pipelines.study.archive).
EPISODES_TABLE = "episodes.csv.gz"

# values files a tuner reads (navtuner_cli.policy)
BEST_VALUES_FILE = "best_values.json"
BEST_VALUES_STEM = "best_values"  # its figure, best_values.png
STATIC_BEST_FILE = "static_best.json"

# a collection (navtuner_cli.pipelines.collection, learn.dataset)
DATASET_FILE = "dataset.npz"

# a static search (navtuner_cli.pipelines.static_search)
STORAGE_NAME = "optuna.sqlite"
TRIALS_FILE = "static_trials.csv"
STATIC_SEARCH_STEM = "static_search"  # its figure

# a trained model (DQN: the run folder; supervised: models/<preset>/)
MODEL_FILE = "model.pt"
TRAIN_LOG_FILE = "train_log.csv"
MODELS_DIR = "models"

# a DQN training (navtuner_cli.pipelines.dqn_training, .greedy_evaluation)
TRAIN_STATE_FILE = "train_state.pt"
TRAIN_CURVES_FILE = "train_curves.png"
SNAPSHOT_DIR = "snapshots"
TRAIN_LOG_COLUMNS = (
    "rollout", "steps", "return", "outcome", "success", "sr_window", "epsilon", "loss", "lr",
)  # fmt: skip
EVAL_LOG = "eval_log.csv"
EVAL_REFERENCE_FILE = "eval_reference.csv"
GREEDY_CURVE_FILE = "greedy_curve.png"
EVAL_COLUMNS = ("rollout", "episodes", "successes", "sr", "sr_lo", "sr_hi", "spl")
EVAL_REFERENCE_COLUMNS = (
    "config", "max_depth", "planner_frequency", "episodes", "successes", "sr",
    "sr_lo", "sr_hi", "dv", "best",
)  # fmt: skip

# the staged study (navtuner_cli.pipelines.study)
STUDY_STATE_FILE = "reproduce.json"

# the tuner files shipped with the package (navtuner_cli.policy.shipped)
SHIPPED_DIR = "shipped"  # navtuner_cli/shipped/
SHIPPED_MANIFEST = "manifest.json"

# episode replays (navtuner replay)
REPLAY_DIR = "replays"
