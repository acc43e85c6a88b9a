"""Every rule of the config says what its value means, and its unit agrees with the schema's."""

from __future__ import annotations

import dataclasses
import inspect
import re
import typing

from navtuner_cli.config import NavTunerConfig, rules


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
