"""`navtuner config show | groups | describe` from the command line."""

from __future__ import annotations

import re

import pytest
import yaml
from cli_run import run_cli as _run  # noqa: E402

from navtuner_cli.config import conf_dir, config_group, first_comment, rules


def test_show_prints_the_composed_config(capsys):
    code, out, err = _run(["config", "show", "tuner=dqn_7d", "world=campus"], capsys)
    assert code == 0, err
    data = yaml.safe_load(out)
    assert (data["tuner"]["name"], data["tuner"]["dqn"]["rollouts"]) == ("dqn_7d", 4000)
    assert data["world"]["name"] == "campus" and data["world"]["data"] == "campus.yaml"
    code, out, _ = _run(["config", "show", "-k", "tuner.dqn.rollouts", "tuner=dqn_7d"], capsys)
    assert code == 0 and out == "tuner.dqn.rollouts: 4000\n"


@pytest.mark.parametrize(
    ("argv", "message"),
    [
        (["show", "tuner=dqn_8d"], "Could not find 'tuner/dqn_8d'; choose one of: chooser, chooser_s1"),
        (["show", "obstacles.fraction=2"], "obstacles.fraction must be in [0, 1], got 2.0"),
        (["show", "nosuchkey=1"], "nosuchkey"),
        (["show", "--key", "tuner.dqx"], "unknown config key 'tuner.dqx'; did you mean tuner.dqn?"),
        (["groups", "tunr"], "unknown config group 'tunr'; did you mean tuner?"),
        (["describe", "tuner.dqn.rollout"],
         "unknown config key 'tuner.dqn.rollout'; did you mean tuner.dqn.rollouts"),
        (["describe", "tuner.dqn.rollouts", "world=atlantis"], "world/atlantis"),
    ],
)  # fmt: skip
def test_a_bad_key_or_override_is_one_line_and_exit_2(capsys, argv, message):
    code, out, err = _run(["config", *argv], capsys)
    assert code == 2 and out == ""
    assert err.startswith("error: ") and message in err and err.count("\n") == 1, err


def test_groups_lists_every_group_with_its_presets_and_their_first_comment_line(capsys):
    code, out, err = _run(["config", "groups"], capsys)
    assert code == 0, err
    heads = [line.split()[0] for line in out.splitlines() if not line.startswith(" ")]
    # In the order of conf/config.yaml's defaults list.
    listed = [next(iter(d)) for d in yaml.safe_load((conf_dir() / "config.yaml").read_text())["defaults"]
              if isinstance(d, dict) and not next(iter(d)).startswith("optional")]  # fmt: skip
    assert heads[: len(listed)] == listed and listed[:3] == ["obstacles", "sensor", "planner"]
    assert {"tuner", "planner", "executor", "experiment", "collect", "static", "sweep"} <= set(heads)
    for group in ("world", "tuner", "experiment"):
        for preset in config_group(group).presets:
            assert re.search(rf"^  [ *] {preset.name} +{re.escape(preset.description)}$", out, re.M)


def test_groups_of_one_group_marks_its_default(capsys):
    code, out, _ = _run(["config", "groups", "tuner"], capsys)
    lines = out.splitlines()
    assert code == 0 and lines[0] == "tuner  (select with tuner=PRESET; default fixed)"
    assert len(lines) == 1 + len(config_group("tuner").presets)
    assert [ln.split()[1] for ln in lines[1:] if ln.startswith("  *")] == ["fixed"]
    described = first_comment(conf_dir() / "tuner" / "dqn_7d.yaml")
    assert f"    dqn_7d             {described}" in lines


def test_describe_a_key(capsys):
    code, out, err = _run(["config", "describe", "tuner.dqn.rollouts"], capsys)
    assert code == 0, err
    assert out.splitlines() == [
        f"tuner.dqn.rollouts: {rules()['tuner.dqn.rollouts'].doc}",
        "  type:     int",
        "  allowed:  an integer >= 1",
        "  unit:     episodes",
        "  default:  1000",
    ]
    code, out, _ = _run(["config", "describe", "tuner.dqn.rollouts", "tuner=dqn_7d"], capsys)
    assert code == 0 and "  value:    4000" in out.splitlines()


@pytest.mark.parametrize(
    ("key", "lines"),
    [
        ("obstacles.fraction", ["  type:     float", "  allowed:  in [0, 1]", "  default:  0.0"]),
        ("planner.max_depth", ["  allowed:  in [1, 5.5]", "  unit:     m", "  default:  3.0"]),
        ("episode.timeout", ["  allowed:  > 0", "  unit:     s", "  default:  300.0"]),
        ("obstacles.types", ["  type:     list of str", "  default:  [cylinder_r015]"]),
        ("tuner.dqn.train_seed", ["  type:     int or null", "  default:  null"]),
        ("tuner.dqn.eps_schedule", ["  allowed:  one of linear, exponential", "  unit:     -"]),
        ("world.data", ['  default:  ""']),
    ],
)
def test_describe_gives_type_range_unit_and_default(capsys, key, lines):
    code, out, err = _run(["config", "describe", key], capsys)
    assert code == 0, err
    assert out.splitlines()[0] == f"{key}: {rules()[key].doc}"
    assert set(lines) <= set(out.splitlines())


def test_describe_a_section_lists_its_keys(capsys):
    from navtuner_cli.spec import DQNSpec

    code, out, err = _run(["config", "describe", "tuner.dqn"], capsys)
    assert code == 0, err
    lines = out.splitlines()
    names = [f.name for f in DQNSpec.__dataclass_fields__.values()]
    assert lines[0] == f"tuner.dqn: {len(names)} keys (name, type, default, meaning)"
    assert [ln.split()[0] for ln in lines[1:]] == names
    assert re.search(r"^  rollouts +int +1000 episodes +training episodes in total$", out, re.M)
    code, out, _ = _run(["config", "describe", "world"], capsys)
    assert code == 0 and "  presets: barn, campus, maze, office, sector (navtuner config groups world)" in out
