"""`navtuner config`: the composed config, its groups and presets, what a key means."""

from __future__ import annotations

from typing import Annotated

import typer

from navtuner_cli.commands import complete_key, overrides_argument

app = typer.Typer(
    name="config",
    help="Show the composed config, list the config groups, describe a key.",
    no_args_is_help=True,
)

OverridesArg = overrides_argument("tuner=dqn_7d world=campus")


@app.command("show")
def show(
    overrides: OverridesArg = None,
    key: Annotated[
        str,
        typer.Option(
            "--key",
            "-k",
            help="Print only this key or section, e.g. tuner.dqn.",
            autocompletion=complete_key,
        ),
    ] = "",
) -> None:
    """Print the config composed with the overrides, as YAML."""
    from navtuner_cli.config import config_yaml

    typer.echo(config_yaml(list(overrides or []), key), nl=False)


@app.command("groups")
def groups(
    group: Annotated[
        str | None, typer.Argument(help="Only this group, e.g. tuner.", show_default=False)
    ] = None,
) -> None:
    """List the config groups, their presets and what each preset is (* the default)."""
    from navtuner_cli.config import config_group, config_groups

    shown = config_groups() if group is None else [config_group(group)]
    lines = []
    for g in shown:
        lines.append(f"{g.name}  (select with {g.name}=PRESET; default {g.default or 'none'})")
        width = max(len(p.name) for p in g.presets) + 2
        for p in g.presets:
            mark = "*" if p.name == g.default else " "
            lines.append(f"  {mark} {p.name:<{width}}{p.description}".rstrip())
    typer.echo("\n".join(lines))


@app.command("describe")
def describe(
    key: Annotated[
        str,
        typer.Argument(
            help="A dotted key, e.g. tuner.dqn.rollouts, or a section, e.g. tuner.dqn.",
            show_default=False,
            autocompletion=complete_key,
        ),
    ],
    overrides: OverridesArg = None,
) -> None:
    """Say what a config key is: type, allowed values, unit, default and meaning."""
    from navtuner_cli.config import config_groups, key_docs

    docs = key_docs(key, list(overrides or []))
    key = key.rstrip(".")
    value = "value" if overrides else "default"
    if len(docs) == 1 and docs[0].key == key:
        d = docs[0]
        lines = [f"{d.key}: {d.rule.doc}", f"  type:     {d.rule.type_name()}"]
        lines.append(f"  allowed:  {d.rule.describe()}")
        if d.rule.items is not None:
            lines.append(f"  each:     {d.rule.items.describe()}")
        lines.append(f"  unit:     {d.rule.unit or '-'}")
        lines.append(f"  {value + ':':<9} {_text(d.value)}")
        typer.echo("\n".join(lines))
        return
    names = [d.key[len(key) + 1 :] for d in docs]
    values = [_text(d.value) + (f" {d.rule.unit}" if d.rule.unit else "") for d in docs]
    w_name, w_type = max(map(len, names)) + 2, max(len(d.rule.type_name()) for d in docs) + 2
    w_value = max(map(len, values)) + 2
    lines = [f"{key}: {len(docs)} keys (name, type, {value}, meaning)"]
    group = next((g for g in config_groups() if g.name == key), None)
    if group is not None:
        presets = ", ".join(p.name for p in group.presets)
        lines.append(f"  presets: {presets} (navtuner config groups {key})")
    for name, d, v in zip(names, docs, values, strict=True):
        lines.append(f"  {name:<{w_name}}{d.rule.type_name():<{w_type}}{v:<{w_value}}{d.rule.doc}")
    typer.echo("\n".join(lines))


def _text(value) -> str:
    """A value as an override writes it: null, true, [256, 128], {}."""
    if value is None:
        return "null"
    if isinstance(value, bool):
        return str(value).lower()
    if isinstance(value, list | tuple):
        return "[" + ", ".join(_text(v) for v in value) + "]"
    if isinstance(value, dict):
        return "{" + ", ".join(f"{k}: {_text(v)}" for k, v in value.items()) + "}"
    return str(value) if value != "" else '""'


def register(root: typer.Typer) -> None:
    root.add_typer(app, name="config")
