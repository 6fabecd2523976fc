"""The ``nuslice`` console script: the signal handlers first, then the (heavy) command line.

The module-level order matters: :func:`~nuslice.cli.signals.install_early` runs
before numpy, trimesh and matplotlib are imported, so a Ctrl-C in the first
instant is honoured (one line, exit 130) instead of being swallowed by an import.
"""

import sys

from ._allocator import tune_allocator
from ._early import end, ignore_late, install_early

install_early()
tune_allocator()  # this process only: freed temporaries are reused, not faulted in again

from .main import main  # noqa: E402  (after the handlers, by design)

__all__ = ["run"]


def run() -> int:
    """Run the command line on ``sys.argv`` and return its exit status."""
    status = main(sys.argv[1:])
    ignore_late()  # the work is done: a signal now must not turn it into a failure
    return end(status)
