"""What the command line reports besides success, with the exit codes.

``InputError`` is bad input (exit 2): one line naming the file, the key path and the
problem.  ``RunError`` is a run that failed after its input was accepted (exit 1).
``RunStopped`` is a run stopped on a signal after writing its checkpoint (exit 128 + the
signal's number, as a shell reports a process the signal ended).
"""
from __future__ import annotations


class InputError(Exception):
    """Bad input: ``str(error)`` is the one line ``FILE: KEY: MESSAGE``.

    ``key`` is a dotted key path with list indices (``shapes.grain.blockiness[0]``), or a
    location such as ``line 3, column 7``; an empty key (a missing file) is left out.
    """

    exit_code = 2

    def __init__(self, file: str, key: str, message: str) -> None:
        self.file = str(file)
        self.key = key
        self.message = message
        super().__init__(str(self))

    def __str__(self) -> str:
        parts = [self.file, self.key, self.message] if self.key else [self.file, self.message]
        # One line whatever the message holds: a newline would split the report.
        return ": ".join(parts).replace("\n", " ")


class RunError(Exception):
    """A run that failed (instability, lost particle, solver failure past its budget)."""

    exit_code = 1

    def __init__(self, message: str) -> None:
        self.message = message
        super().__init__(message)


class RunStopped(Exception):
    """A run that stopped on a signal (pardem.stop_signals) after its checkpoint; every
    rank raises it after the same step."""

    def __init__(self, message: str, signal_number: int) -> None:
        self.message = message
        self.exit_code = 128 + signal_number
        super().__init__(message)


# pardem raises these on every rank together (an error found on one rank is agreed on
# first), so collective clean-up may follow them; any other exception may be one rank's
# alone (a bug), and only the abort (pardem.parallel.abort) may follow it.
AGREED_ERRORS = (InputError, RunError, RunStopped)
