"""Running the `navtuner` command line inside a test: its exit code, stdout and stderr."""

from __future__ import annotations

from navtuner_cli.cli import main


def run_cli(argv, capsys) -> tuple[int, str, str]:
    """`navtuner ARGV` in this process; (exit code, stdout, stderr) as pytest captured them."""
    try:
        main(argv)
        code = 0
    except SystemExit as exc:
        code = exc.code or 0
    out = capsys.readouterr()
    return code, out.out, out.err
