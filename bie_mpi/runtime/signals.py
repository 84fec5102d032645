"""Signals: SIGTERM / SIGINT (a scheduler's time limit, Ctrl-C) raise `Interrupted`.

`Interrupted` is a BaseException, like KeyboardInterrupt, so no `except Exception` swallows it; it
is raised in the main thread of each rank, and the second signal is ignored so clean-up
(results.writer.write removing its temporary file) is not cut short. The CLI (app.cli) turns it
into one line and exit status 128 + signal (143 SIGTERM, 130 SIGINT).
"""
import signal


class Interrupted(BaseException):
    """SIGTERM or SIGINT arrived; `signum` says which."""

    def __init__(self, signum):
        self.signum = signum
        super().__init__(signal.Signals(signum).name)

    @property
    def exit_status(self):
        return 128 + self.signum


def _handler(signum, frame):
    for s in (signal.SIGTERM, signal.SIGINT):
        signal.signal(s, signal.SIG_IGN)  # one clean-up, not two
    raise Interrupted(signum)


def install_signal_handlers():
    for s in (signal.SIGTERM, signal.SIGINT):
        signal.signal(s, _handler)
