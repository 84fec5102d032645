"""The `bie_mpi` logger: the library reports progress through it (rank 0), callers silence or redirect it.

The library only logs (INFO: progress lines; WARNING: conditioning, coarse meshes); it attaches no
handler, so a caller without logging set up sees warnings only (Python's last-resort handler).
`console()` is what the command line uses: INFO lines on stdout and WARNING+ on stderr, each as
`bie_mpi: <message>` (the lines users and scripts read today). `verbose()` does the same for one call
of the Python API.
"""
import contextlib
import logging
import sys

LOGGER = logging.getLogger("bie_mpi")
PREFIX = "bie_mpi: %(message)s"


class _Below(logging.Filter):
    def __init__(self, level):
        super().__init__()
        self.level = level

    def filter(self, record):
        return record.levelno < self.level


def _handlers():
    out = logging.StreamHandler(sys.stdout)
    out.setLevel(logging.INFO)
    out.addFilter(_Below(logging.WARNING))
    err = logging.StreamHandler(sys.stderr)
    err.setLevel(logging.WARNING)
    for h in (out, err):
        h.setFormatter(logging.Formatter(PREFIX))
    return [out, err]


def console():
    """INFO to stdout and WARNING+ to stderr, `bie_mpi: ` first (the CLI's output); idempotent."""
    if not getattr(LOGGER, "_bie_console", False):
        for h in _handlers():
            LOGGER.addHandler(h)
        LOGGER.setLevel(logging.INFO)
        LOGGER.propagate = False
        LOGGER._bie_console = True


@contextlib.contextmanager
def verbose(on):
    """Within the block, progress lines as the CLI prints them when `on` (and no console is set up)."""
    if not on or getattr(LOGGER, "_bie_console", False):
        yield
        return
    handlers, level = _handlers(), LOGGER.level
    for h in handlers:
        LOGGER.addHandler(h)
    LOGGER.setLevel(logging.INFO)
    try:
        yield
    finally:
        for h in handlers:
            LOGGER.removeHandler(h)
        LOGGER.setLevel(level)
