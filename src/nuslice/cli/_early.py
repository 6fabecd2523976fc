"""The first handlers of the entry points: a signal before any work ends the process with one line.

Only ``os``, ``signal`` and ``sys`` are imported here, so the window in which Python's
default handler (a ``KeyboardInterrupt`` traceback) could still fire is as short
as the interpreter's own start-up. See :mod:`nuslice.cli.signals` for the handlers
in force while a command runs.
"""

import os
import signal
import sys


def _die(signum, frame):  # noqa: ARG001
    os.write(2, b"nuslice: interrupted\n" if signum == signal.SIGINT else b"nuslice: terminated\n")
    os._exit(128 + int(signum))


def install_early() -> None:
    """End the process at once, with one line and exit 130 (SIGINT) or 143 (SIGTERM)."""
    for s in (signal.SIGINT, signal.SIGTERM):
        signal.signal(s, _die)


def ignore_late() -> None:
    """Ignore SIGINT and SIGTERM once the command has returned (its outputs are in place).

    The interpreter's own shutdown restores the default handlers it had replaced, so a
    signal in that last instant would end the process silently with a signal status
    although the work is done; ignored signals are left ignored.
    """
    for s in (signal.SIGINT, signal.SIGTERM):
        signal.signal(s, signal.SIG_IGN)


def end(status: int) -> int:
    """Return ``status`` for the interpreter to exit with; an interrupted run (130, 143) ends here at once.

    A ``KeyboardInterrupt`` that comes while an import runs code through ``exec`` of a
    string (scipy's import does, through numpy's) can leave CPython 3.11 marking the
    interrupt as unhandled although the command line caught it: the interpreter then ends
    the process *by* SIGINT after its shutdown, status -2 instead of 130 (9 runs of 30 with
    a SIGINT 0.5 to 0.6 s after the start of a slice, during scipy's import). The run has cleaned up
    (every ``finally`` ran, its one line is printed), so the streams are flushed and the
    process ends with the status it chose.
    """
    if status in (128 + signal.SIGINT, 128 + signal.SIGTERM):
        for stream in (sys.stdout, sys.stderr):
            try:  # noqa: SIM105 (no contextlib: this module stays as cheap to import as it can)
                stream.flush()
            except (OSError, ValueError, AttributeError):
                pass
        os._exit(status)
    return status
