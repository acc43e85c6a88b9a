"""The project's user-facing exception.

Anything a user can cause (a bad override, an unknown world, a missing model
file, a corrupt ledger) raises `NavTunerError` with a one-line message. The CLI
prints it on stderr and exits with code 2, without a traceback.
"""


class NavTunerError(Exception):
    """A problem the user can fix; the message is one line."""

    exit_code = 2

    def __init__(self, message: str):
        super().__init__(" ".join(str(message).split()))
