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
    """End the process with ``status`` once its streams are flushed, without the interpreter's teardown.

    The command has returned: every ``finally`` ran, its outputs are in place and its
    threads are idle. What the interpreter's shutdown would still do (finalise a
    thousand modules, free every array one by one, join the idle worker threads) took
    0.1 to 0.2 s after a slice of a million faces; ``os._exit`` skips it. Only when a
    stream cannot be flushed (standard output a closed pipe) is the status returned,
    for the interpreter to report the error at its exit as it always has.

    An interrupted run (130, 143) ends here whatever its streams say: a
    ``KeyboardInterrupt`` that comes while an import runs code through ``exec`` of a
    string (scipy's import does, through numpy's) can leave CPython 3.11 marking the
    interrupt as unhandled although the command line caught it: the interpreter then ends
    the process *by* SIGINT after its shutdown, status -2 instead of 130 (9 runs of 30 with
    a SIGINT 0.5 to 0.6 s after the start of a slice, during scipy's import).
    """
    interrupted = status in (128 + signal.SIGINT, 128 + signal.SIGTERM)
    for stream in (sys.stdout, sys.stderr):
        try:  # noqa: SIM105 (no contextlib: this module stays as cheap to import as it can)
            if stream is not None:
                stream.flush()
        except (OSError, ValueError, AttributeError):
            if not interrupted:
                return status
    os._exit(status)
