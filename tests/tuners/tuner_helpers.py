"""Helpers of the tuner tests: synthetic worlds, best-value tables and tiny
model checkpoints (built here so no test depends on a trained run)."""

import json

import numpy as np

from navtuner_cli import params as P
from navtuner_cli.spec import DQNSpec, EpisodeSpec
from navtuner_cli.tuners.base import Observation, TunerContext
from navtuner_cli.worlds.base import World

# A best-values table in the format `navtuner collect` writes.
TABLE = {
    "version": 1,
    "rhos": [0.75, 1.0, 1.25, 1.5],
    "parameters": {
        "max_depth": {"best": [1.5, 2.5, 3.5, 4.0], "candidates": []},
        "planner_frequency": {"best": [1.0, 0.5, 0.25, 0.25], "candidates": []},
    },
}


def write_table(path, table=TABLE):
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(json.dumps(table))
    return path


def density_world(rho_regions, area=(-10.0, -10.0, 10.0, 10.0), requested=100) -> World:
    """A 20 m square world whose density regions are `rho_regions` (rows = y)."""
    return World(
        name="synthetic",
        bounds=(-10.0, -10.0, 10.0, 10.0),
        walls=np.zeros((0, 4)),
        obstacles=[],
        start=(0.0, 0.0, 0.0),
        goal=(5.0, 5.0),
        seed=0,
        requested=requested,
        placed=requested,
        region_area=area,
        rho_regions=np.asarray(rho_regions, dtype=float),
    )


def context(spec: EpisodeSpec | None = None, world: World | None = None) -> TunerContext:
    spec = spec or EpisodeSpec()
    world = world or density_world([[1.0]])
    return TunerContext(spec=spec, world=world, params=P.DEFAULTS, rng=np.random.default_rng(0))


def observation(x=0.0, y=0.0, egocircle=None, scan=None, params=P.DEFAULTS, t=2.0) -> Observation:
    return Observation(
        t=t,
        pose=np.array([x, y, 0.0]),
        egocircle=np.full(512, 0.5) if egocircle is None else egocircle,
        scan=np.full(128, 3.0) if scan is None else scan,
        params=params,
    )


def save_supervised(
    path, task="classifier", arch="mlp", space="2d", observation="egocircle", n_obs=512, seed=0
):
    """An untrained (seeded) supervised model checkpoint."""
    from navtuner_cli.policy.networks import (
        SupervisedModel,
        SupervisedNet,
        build_net,
        net_config,
        seeded,
    )

    names = P.space(space)
    heads = [len(P.BINS[n]) for n in names] if task == "classifier" else [1] * len(names)
    cfg = net_config(arch, n_obs, len(names), heads, [32, 16], observation == "egocircle")
    with seeded(seed):
        net = build_net(SupervisedNet, cfg)
    model = SupervisedModel(net, task, names, cfg)
    model.save(path, space=space, observation=observation)
    return model


def save_dqn(path, arch="mlp", space="2d", observation="egocircle", n_obs=512, seed=0):
    from navtuner_cli.learn import known_answer as K
    from navtuner_cli.learn.dqn import DQNAgent
    from navtuner_cli.policy import actions

    # space library: a DQN over the members of a 3-member library
    codec = actions.Members(K.member_library(3)) if space == "library" else P.space(space)
    agent = DQNAgent(
        arch,
        n_obs,
        codec,
        DQNSpec(buffer_size=16),
        hidden=[32, 16],
        circular=observation == "egocircle",
        seed=seed,
    )
    agent.save(path, space=space, observation=observation, include_buffer=False)
    return agent


def save_chooser(path, arch="mlp", n_obs=512):
    """A chooser over two members (the defaults and max_depth 1.5), trained a little on
    the chooser's known-answer problem."""
    from navtuner_cli.learn import chooser as C
    from navtuner_cli.learn import known_answer as K
    from navtuner_cli.policy import checkpoint

    x, y, _ = K.member_choice(40, k=2, seed=0, n_obs=n_obs)
    model, metrics, _ = C.train(x, y, C.ChooserSettings(arch=arch, epochs=2), seed=0)
    members = [
        {"name": n, "params": P.DEFAULTS.replace(**over).as_dict(), "sr": 0.5, "adds": 1,
         "coverage": 0.5}
        for n, over in (("a", {}), ("b", {"max_depth": 1.5}))
    ]  # fmt: skip
    meta = checkpoint.standard_meta(
        kind=C.KIND, arch=arch, observation="egocircle", net=model.net_cfg, margin=0.0,
        library={"format": "navtuner-library/1", "members": members}, metrics=metrics,
    )  # fmt: skip
    return checkpoint.save(path, model.state(), meta)


def empty_shipped_folder(tmp_path, monkeypatch):
    """An empty shipped folder (navtuner_cli/shipped/) in place of the package's."""
    from navtuner_cli.policy import shipped

    folder = tmp_path / "shipped"
    folder.mkdir()
    (folder / "manifest.json").write_text('{"version": 1, "files": []}')
    monkeypatch.setattr(shipped, "ROOT", folder)
    return folder
