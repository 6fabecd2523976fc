"""``python -m nuslice``: the signal handlers first, then the command line (see :mod:`nuslice.cli.entry`)."""

import sys

from .cli._allocator import tune_allocator
from .cli._early import end, ignore_late, install_early

install_early()
tune_allocator()  # this process only: freed temporaries are reused, not faulted in again

from .cli.main import main  # noqa: E402  (after the handlers, by design)

status = main()
ignore_late()  # the work is done: a signal now must not turn it into a failure
sys.exit(end(status))
