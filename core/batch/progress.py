"""The batch's progress on stderr: takes done, failed and remaining, and the time left."""

import sys
import time


def line(done, failed, total, elapsed, kept=0):
    """The progress text.

    Parameters
    ----------
    done, failed, total : int
        Takes finished (failed ones included), failed, and in all.
    elapsed : float
        Seconds since the first take started.
    kept : int
        Of ``done``, the takes an earlier run finished (they give no rate).

    Returns
    -------
    str
    """
    left = total - done
    if done > kept and left:
        eta = f"about {clock(elapsed / (done - kept) * left)} left"
    else:
        eta = "time left unknown" if left else f"took {clock(elapsed)}"
    return f"batch: {done} of {total} done ({failed} failed), {left} remaining, {eta}"


def clock(seconds):
    """Seconds as H:MM:SS (M:SS under an hour).

    Parameters
    ----------
    seconds : float

    Returns
    -------
    str
    """
    s = int(round(seconds))
    h, m, s = s // 3600, s // 60 % 60, s % 60
    return f"{h}:{m:02d}:{s:02d}" if h else f"{m}:{s:02d}"


class Bar:
    """Progress redrawn in place on a terminal, a line per take elsewhere (a log).

    Parameters
    ----------
    total : int
        Takes in all.
    stream : file
        Default: ``sys.stderr``.
    timer : callable() -> float
        Seconds; default ``time.monotonic``.
    """

    def __init__(self, total, stream=None, timer=time.monotonic):
        self.total, self.done, self.failed, self.kept = total, 0, 0, 0
        self.stream = stream or sys.stderr
        self.timer = timer
        self.start = timer()
        self.tty = hasattr(self.stream, "isatty") and self.stream.isatty()

    def keep(self, takes, failed, message):
        """Count takes an earlier run finished (see :meth:`advance`)."""
        self.kept += takes
        self.advance(takes, failed, message)

    def advance(self, takes, failed, message=None):
        """Count finished takes and show the progress.

        Parameters
        ----------
        takes, failed : int
            Takes of the finished job, and how many of them failed.
        message : str or None
            A line to show above the bar (a failure's reason).
        """
        self.done += takes
        self.failed += failed
        text = line(self.done, self.failed, self.total, self.timer() - self.start, self.kept)
        if self.tty:
            self.stream.write("\r\033[K" + (f"{message}\n" if message else "") + text)
            if self.done == self.total:
                self.stream.write("\n")
        else:
            self.stream.write((f"{message}\n" if message else "") + text + "\n")
        self.stream.flush()
