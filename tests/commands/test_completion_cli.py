"""Shell completion: the script on offer, and the completion of every command's Hydra
override arguments (group presets, dotted keys) as each shell asks for it."""

from __future__ import annotations

import pytest
from cli_run import run_cli as _run  # noqa: E402


def _complete(monkeypatch, capsys, line: str, shell: str = "zsh") -> str:
    """What `navtuner` answers a shell asking to complete `line` (typer's protocol)."""
    monkeypatch.setenv("_NAVTUNER_COMPLETE", f"complete_{shell}")
    if shell == "bash":
        words = line.split(" ")
        monkeypatch.setenv("COMP_WORDS", line)
        monkeypatch.setenv("COMP_CWORD", str(len(words) - 1))
    else:
        monkeypatch.setenv("_TYPER_COMPLETE_ARGS", line)
    code, out, err = _run([], capsys)
    assert code == 0, err
    return out


@pytest.mark.parametrize(
    "command", ["run", "sweep", "collect", "tune-static", "train dqn", "train supervised",
                "reproduce", "bench", "world render", "world info", "config show"],
)  # fmt: skip
def test_every_override_argument_completes_keys_and_presets(monkeypatch, capsys, command):
    out = _complete(monkeypatch, capsys, f"navtuner {command} tuner=dqn_7", "bash")
    assert out.split() == ["tuner=dqn_7d", "tuner=dqn_7d_barn", "tuner=dqn_7d_s1", "tuner=dqn_7d_s2"]
    out = _complete(monkeypatch, capsys, f"navtuner {command} seed=1 tuner.dqn.ro", "bash")
    assert out.split() == ["tuner.dqn.rollouts="]


def test_bash_completes_the_value_of_a_word_it_split_at_the_equals_sign(monkeypatch, capsys):
    # bash breaks `tuner=dqn_7` into `tuner`, `=`, `dqn_7` and replaces only the last
    out = _complete(monkeypatch, capsys, "navtuner run world=maze tuner = dqn_7", "bash")
    assert out.split() == ["dqn_7d", "dqn_7d_barn", "dqn_7d_s1", "dqn_7d_s2"]


def test_zsh_completion_carries_each_candidates_help(monkeypatch, capsys):
    out = _complete(monkeypatch, capsys, "navtuner sweep tuner.dqn.ro")
    assert '"tuner.dqn.rollouts=":"training episodes in total"' in out
    out = _complete(monkeypatch, capsys, "navtuner config describe tuner.dqn.ro")
    assert '"tuner.dqn.rollouts":"training episodes in total"' in out


def test_the_completion_script_is_on_offer(capsys, monkeypatch):
    import typer.completion

    # typer finds the shell from the process tree, which a detached run may lack
    monkeypatch.setattr(typer.completion, "_get_shell_name", lambda: "bash")
    code, out, err = _run(["--show-completion", "bash"], capsys)
    assert code == 0, err
    assert "_NAVTUNER_COMPLETE=complete_bash" in out and "complete -o default -F" in out
    code, out, _ = _run(["--help"], capsys)
    assert "--install-completion" in out and "--show-completion" in out
