"""The project's user-facing exception.

Anything a user can cause (a bad override, an unknown world, a missing model
file, a corrupt ledger) raises `NavTunerError` with a one-line message. The CLI
prints it on stderr and exits with code 2, without a traceback.
"""


# Exit codes of the CLI: 0 done; 2 a user error (one line on stderr, nothing
# half-written); 3 the work finished but some episodes raised (a sweep, a
# collection or a static search: the summary says how many, their tracebacks are
# in the ledgers and sweep.log, `--retry-errors` runs them again); 130 Ctrl-C.
EXIT_USER_ERROR = 2
EXIT_EPISODE_ERRORS = 3
EXIT_INTERRUPTED = 130


class NavTunerError(Exception):
    """A problem the user can fix; the message is one line."""

    exit_code = EXIT_USER_ERROR
    label = "error"  # the CLI prints "<label>: <message>"

    def __init__(self, message: str):
        super().__init__(" ".join(str(message).split()))


class Interrupted(NavTunerError):
    """Ctrl-C: the work stopped with nothing half-written; the message says how to go on.
    Exit code 130, as a shell reports a process ended by SIGINT."""

    exit_code = EXIT_INTERRUPTED
    label = "interrupted"


def first_line(exc: BaseException) -> str:
    """The first line of an exception's message (its type's name when it has none), for
    one-line errors that wrap another library's."""
    text = str(exc).strip()
    return text.splitlines()[0] if text else type(exc).__name__
