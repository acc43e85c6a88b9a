"""The per-episode chooser tuner: one library member, picked from the first observation.

It reads a trained chooser (`tuner.model=PATH`, or the newest
runs/**/models/<tuner.name>/model.pt; navtuner_cli.policy.chooser), whose
checkpoint holds the library it was trained on. `reset` applies member 0 (the
library's best single setting); the first `act` (t = one tuner period, 2 s)
picks the member from the egocircle it sees and every later call holds it; the
episode's result keeps the member's name (`result.extra.tuner.member`). The
members give all seven parameters, so the planner's configured values never
leak into a member.
"""

from __future__ import annotations

import numpy as np
import torch

from navtuner_cli.errors import NavTunerError
from navtuner_cli.params import Params
from navtuner_cli.policy import checkpoint
from navtuner_cli.policy import library as lib
from navtuner_cli.spec import TunerSpec
from navtuner_cli.tuners.base import Observation, TunerContext
from navtuner_cli.tuners.learned import expected_obs_size
from navtuner_cli.tuners.lookup import model_path


def load(path, arch: str | None = None):
    """(Chooser, library table, meta) of a chooser checkpoint."""
    from navtuner_cli.policy.chooser import KIND, Chooser

    expect = {"kind": KIND} if arch is None else {"kind": KIND, "arch": arch}
    state, meta = checkpoint.load(path, expect)
    try:
        table = lib.validate(meta["library"], f"the library inside {path}")
        chooser = Chooser.from_state(state, meta["net"], float(meta.get("margin", 0.0)))
    except (KeyError, TypeError, RuntimeError) as exc:
        first = str(exc).strip().splitlines()[0] if str(exc).strip() else type(exc).__name__
        raise NavTunerError(f"checkpoint {path} does not fit its metadata: {first}") from None
    if chooser.k != len(table["members"]):
        raise NavTunerError(
            f"checkpoint {path} scores {chooser.k} members, its library has {len(table['members'])}"
        )
    return chooser, table, meta


class ChooserTuner:
    def __init__(self, spec: TunerSpec, runs_dir="runs"):
        if spec.observation != "egocircle":
            raise NavTunerError("a chooser reads the egocircle: set tuner.observation=egocircle")
        self.name = spec.name
        self.path = model_path(spec, runs_dir)
        self.chooser, self.library, self.meta = load(self.path, spec.arch)
        self.members: list[Params] = lib.member_params(self.library)
        self.n_obs = int(self.meta["net"]["n_obs"])
        self.choice: int | None = None

    def reset(self, context: TunerContext) -> Params:
        torch.set_num_threads(1)
        n = expected_obs_size("egocircle", context)
        if n != self.n_obs:
            raise NavTunerError(
                f"model {self.path} reads {self.n_obs} egocircle values, this episode gives {n}"
            )
        self.choice = None
        return self.members[0]

    def act(self, observation: Observation) -> Params:
        if self.choice is None:
            x = np.asarray(observation.egocircle, dtype=np.float32).reshape(1, -1)
            self.choice = int(self.chooser.choose(np.nan_to_num(x, nan=1.0))[0])
        return self.members[self.choice]

    def record(self) -> dict:
        """What the episode's result keeps of this tuner: the member it held after its
        first decision (member 0 when the episode ended before one)."""
        j = 0 if self.choice is None else self.choice
        return {"member": self.library["members"][j]["name"], "member_index": j}
