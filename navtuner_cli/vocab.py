"""The tuner vocabulary: kinds, architectures, observations and the study's presets.

One home for the names that config validation, the tuner registry, the networks,
the trainings and the study all speak; a preset listed here has its file in
conf/tuner/<preset>.yaml (a test keeps the two in step).
"""

from __future__ import annotations

from itertools import product

# Every tuner kind (tuner.kind); the kinds that load a trained model, and those whose inputs the study
# makes whatever the preset (best values for the oracle; nothing for fixed).
TUNER_KINDS = ("fixed", "oracle", "classifier", "regressor", "dqn", "static", "chooser")
LEARNED_KINDS = ("classifier", "regressor", "dqn")
# The kinds that read a trained model file (a chooser's holds its library too).
MODEL_KINDS = (*LEARNED_KINDS, "chooser")
SUPERVISED_KINDS = ("classifier", "regressor")
MADE_BY_STUDY_KINDS = ("fixed", "oracle")

ARCHS = ("linear", "mlp", "cnn")  # tuner.arch of a supervised tuner
INITS = ("scratch", "warm")  # tuner.init of a DQN tuner
OBSERVATIONS = ("egocircle", "scan")  # tuner.observation

# The six supervised presets the paper trains: classifier / regressor x linear, mlp, cnn.
SUPERVISED_PRESETS = tuple(f"{k}_{a}" for k, a in product(SUPERVISED_KINDS, ARCHS))

# The scales of the whole study: `navtuner reproduce --scale`, conf/reproduce/<scale>.yaml.
SCALES = ("smoke", "quick", "paper")

# The tuner space whose actions are the members of a library (policy.actions.Members).
LIBRARY_SPACE = "library"
