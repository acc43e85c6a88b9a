"""What `navtuner config` reads: the groups and their presets, each key's rule with its
meaning and unit, the nearest keys to a wrong one, and the completion of overrides."""

from __future__ import annotations

import dataclasses
import inspect
import re
import typing

import pytest

from navtuner_cli.config import (
    NavTunerConfig,
    compose,
    conf_dir,
    config_group,
    config_groups,
    config_yaml,
    first_comment,
    key_completions,
    key_docs,
    override_completions,
    rules,
)
from navtuner_cli.errors import NavTunerError


def test_every_rule_says_what_its_value_means():
    assert [k for k, r in rules().items() if not r.doc.strip()] == []


def _field_comments(cls, prefix: str = "") -> dict[str, str]:
    """The trailing comment of every schema field that has one, by dotted key."""
    notes = dict(re.findall(r"^    (\w+): [^\n#]*#([^\n]*)$", inspect.getsource(cls), re.M))
    hints = typing.get_type_hints(cls)
    out = {}
    for f in dataclasses.fields(cls):
        if dataclasses.is_dataclass(hints[f.name]):
            out |= _field_comments(hints[f.name], f"{prefix}{f.name}.")
        elif f.name in notes:
            out[f"{prefix}{f.name}"] = notes[f.name]
    return out


def test_a_unit_in_a_schema_comment_is_the_unit_of_its_rule():
    comments = _field_comments(NavTunerConfig)
    units = {k: re.findall(r"\[([^\]]+)\]", c)[0] for k, c in comments.items() if "[" in c}
    assert len(units) > 40  # the comments were found at all
    assert {k: rules()[k].unit for k in units} == units


def test_the_tunable_parameters_carry_their_units_and_bins():
    from navtuner_cli import params as P

    for name in P.NAMES:
        rule = rules()[f"planner.{name}"]
        assert rule.unit == P.UNITS[name] and P.SYMBOLS[name] in rule.doc
        assert ", ".join(f"{b:g}" for b in P.BINS[name]) in rule.doc


def test_groups_are_the_folders_the_root_config_selects_from():
    # conf/hydra is Hydra's own, conf/reproduce the scales of `navtuner reproduce`
    folders = {p.name for p in conf_dir().iterdir() if p.is_dir()} - {"hydra", "reproduce"}
    groups = config_groups()
    assert {g.name for g in groups} == folders
    for g in groups:
        assert [p.name for p in g.presets] == sorted(f.stem for f in (conf_dir() / g.name).glob("*.yaml"))
        assert g.default is None or g.default in [p.name for p in g.presets]
    by_name = {g.name: g for g in groups}
    assert by_name["tuner"].default == "fixed" and by_name["experiment"].default is None


def test_every_preset_has_a_one_line_description():
    missing = [f"{g.name}/{p.name}" for g in config_groups() for p in g.presets if not p.description]
    assert missing == []
    dqn_7d = next(p for p in config_group("tuner").presets if p.name == "dqn_7d")
    first = (conf_dir() / "tuner" / "dqn_7d.yaml").read_text().splitlines()[0]
    assert dqn_7d.description == first.lstrip("# ")


@pytest.mark.parametrize(
    ("text", "description"),
    [
        ("# Two lines:\n# the second.\nkey: 1\n", "Two lines:"),
        ("# @package _global_\n# After the directive.\nkey: 1\n", "After the directive."),
        ("\n#\n#   Indented, after an empty one.\n", "Indented, after an empty one."),
        ("key: 1  # a key's comment, not the file's\n# later\n", ""),
        ("", ""),
    ],
)
def test_first_comment_is_the_opening_comments_first_line(tmp_path, text, description):
    path = tmp_path / "preset.yaml"
    path.write_text(text)
    assert first_comment(path) == description


def test_an_unknown_group_names_the_nearest():
    with pytest.raises(NavTunerError, match=r"unknown config group 'tunr'; did you mean tuner\?"):
        config_group("tunr")


def test_key_docs_give_the_rule_and_the_composed_value():
    (doc,) = key_docs("tuner.dqn.rollouts")
    assert (doc.key, doc.rule, doc.value) == ("tuner.dqn.rollouts", rules()["tuner.dqn.rollouts"], 1000)
    (doc,) = key_docs("tuner.dqn.rollouts", ["tuner=dqn_7d"])
    assert doc.value == compose(["tuner=dqn_7d"]).tuner.dqn.rollouts == 4000


def test_a_section_gives_each_of_its_keys():
    from navtuner_cli.spec import DQNSpec

    docs = key_docs("tuner.dqn")
    assert [d.key for d in docs] == [f"tuner.dqn.{f.name}" for f in dataclasses.fields(DQNSpec)]
    assert {d.key: d.value for d in docs}["tuner.dqn.eps_schedule"] == "linear"
    assert len(key_docs("tuner")) == len([k for k in rules() if k.startswith("tuner.")])
    assert key_docs("tuner.dqn.") == docs  # a section as completion writes it


@pytest.mark.parametrize(
    ("key", "near"),
    [
        ("tuner.dqn.rollout", "did you mean tuner.dqn.rollouts, tuner.dqn.warm_rollouts?"),
        ("rollouts", "did you mean tuner.dqn.rollouts?"),
        ("obstacle.fraction", "did you mean obstacles.fraction?"),
        ("episode.timout", "did you mean episode.timeout?"),
        ("tuner.dqm", "did you mean tuner.dqn?"),
        ("zzz", "known: seed, world, obstacles, robot"),
        ("", "known: seed, world, obstacles, robot"),
    ],
)
def test_an_unknown_key_is_one_line_naming_the_nearest(key, near):
    with pytest.raises(NavTunerError) as err:
        key_docs(key)
    assert str(err.value).startswith(f"unknown config key {key!r}; {near}")
    assert "\n" not in str(err.value)


def test_config_yaml_is_the_composed_config_whole_or_one_key():
    import yaml

    data = yaml.safe_load(config_yaml(["tuner=dqn_7d", "world=campus"]))
    assert (data["tuner"]["name"], data["world"]["name"]) == ("dqn_7d", "campus")
    assert set(data) == {f.name for f in dataclasses.fields(NavTunerConfig)}
    assert yaml.safe_load(config_yaml(["tuner=dqn_7d"], "tuner.dqn.rollouts")) == {
        "tuner.dqn.rollouts": 4000
    }
    grid = yaml.safe_load(config_yaml(["experiment=smoke"], "sweep.axes"))["sweep.axes"]
    assert grid == dict(compose(["experiment=smoke"]).sweep.axes)
    with pytest.raises(NavTunerError, match="unknown config key 'tuner.dqx'; did you mean tuner.dqn"):
        config_yaml([], "tuner.dqx")


def _values(completions):
    return [value for value, _ in completions]


def test_completion_offers_groups_and_sections_one_level_at_a_time():
    top = _values(override_completions(""))
    assert {f"{g.name}=" for g in config_groups()} <= set(top)
    assert {"tuner.", "world.", "seed="} <= set(top)
    assert not any(v.count(".") > 1 or v.startswith("tuner.dqn.") for v in top)
    assert _values(override_completions("tu")) == ["tuner=", "tuner."]
    inner = _values(override_completions("tuner."))
    assert {"tuner.kind=", "tuner.dqn.", "tuner.supervised."} <= set(inner)
    assert "tuner.dqn.rollouts=" not in inner
    assert override_completions("tuner.dqn.ro") == [
        ("tuner.dqn.rollouts=", rules()["tuner.dqn.rollouts"].doc)
    ]


def test_completion_after_the_equals_sign_offers_presets_and_choices():
    offered = dict(override_completions("tuner=dqn_7"))
    assert list(offered) == ["tuner=dqn_7d", "tuner=dqn_7d_barn", "tuner=dqn_7d_s1", "tuner=dqn_7d_s2"]
    assert offered["tuner=dqn_7d"] == first_comment(conf_dir() / "tuner" / "dqn_7d.yaml")
    assert _values(override_completions("tuner.dqn.eps_schedule=")) == [
        "tuner.dqn.eps_schedule=linear", "tuner.dqn.eps_schedule=exponential",
    ]  # fmt: skip
    assert _values(override_completions("episode.record_trace=t")) == ["episode.record_trace=true"]
    assert _values(override_completions("obstacles.rho=1.")) == ["obstacles.rho=1.25", "obstacles.rho=1.5"]
    assert override_completions("episode.timeout=") == []  # a number: nothing to offer
    assert override_completions("nosuch=") == []


def test_completion_keeps_hydras_prefixes():
    assert _values(override_completions("+tuner.dqn.ro")) == ["+tuner.dqn.rollouts="]
    assert _values(override_completions("~sweep.ax")) == ["~sweep.axes="]
    assert _values(override_completions("++world=ma")) == ["++world=maze"]


def test_every_completion_continues_what_was_typed():
    for typed in ["", "t", "tuner.", "tuner.dqn.", "world=", "planner.footprint_model=", "+sw"]:
        assert all(v.startswith(typed) for v in _values(override_completions(typed))), typed


def test_key_completion_offers_keys_without_the_equals_sign():
    assert key_completions("tuner.dqn.ro") == [("tuner.dqn.rollouts", rules()["tuner.dqn.rollouts"].doc)]
    assert ("tuner.dqn.", "section") in key_completions("tuner.d")
    top = [k for k, _ in key_completions("")]
    assert "seed" in top and "tuner." in top and all("=" not in k for k in top)
