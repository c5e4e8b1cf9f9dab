r"""Progress on stderr for long runs: bars with count, rate and time left, and one-line notices.

The numerical code takes any ``progress(done, total)`` callable and calls it with the
number of finished and of all work items; the command line passes a :class:`ProgressBar`.
The rate counts from the first report,

.. math:: r = \frac{d - d_0}{t - t_0}, \qquad t_{left} = \frac{N - d}{r},

(:math:`d_0` items done at the first report :math:`t_0`, :math:`N` the total), so items
reused from a checkpoint do not inflate it. :func:`notice` writes one line before a wait that
has no count (a C compilation). Both draw only on a terminal (or with ``GEARCTL_PROGRESS=1``;
``GEARCTL_PROGRESS=0`` silences them), never on stdout, so ``--json`` output stays one clean
object and a script that reads stderr sees only warnings and errors.
"""

import math
import os
import sys
import time
from collections.abc import Callable
from typing import TextIO

_open = None  # the bar whose line is drawn and not yet ended


def enabled(stream: TextIO | None = None) -> bool:
    """Whether progress is shown on ``stream``: ``GEARCTL_PROGRESS=1``, or a terminal unless
    ``GEARCTL_PROGRESS=0``.

    Parameters
    ----------
    stream : file-like, optional
        The stream drawn on (default ``sys.stderr``).

    Returns
    -------
    bool
        True when bars and notices are drawn.
    """
    setting = os.environ.get("GEARCTL_PROGRESS")
    if setting == "1":
        return True
    stream = stream or sys.stderr
    return setting != "0" and bool(getattr(stream, "isatty", lambda: False)())


def notice(text: str, stream: TextIO | None = None) -> bool:
    """Write ``gearctl: text`` as one line on stderr, under the rule of :func:`enabled`.

    A bar whose line is open is ended first (it draws on from the next line).

    Parameters
    ----------
    text : str
        The notice, one line.
    stream : file-like, optional
        Where to write (default ``sys.stderr``).

    Returns
    -------
    bool
        Whether it was written.
    """
    global _open
    stream = stream or sys.stderr
    if not enabled(stream):
        return False
    if _open is not None and _open.stream is stream:
        stream.write("\n")
        _open = None
    stream.write(f"gearctl: {text}\n")
    stream.flush()
    return True


def part(
    progress: Callable[[int, int], None] | None, before: float, share: float, total: float
) -> Callable[[int, int], None] | None:
    """A ``progress(done, total)`` for one stage of a longer run, reporting to ``progress`` on
    the whole run's scale.

    Parameters
    ----------
    progress : callable or None
        The whole run's ``progress(done, total)``; None gives None.
    before : float
        Work of the stages before this one, in the whole run's units.
    share : float
        This stage's work in those units.
    total : float
        The whole run's work.

    Returns
    -------
    callable or None
        ``stage(done, n)`` calls ``progress(round(1000 (before + share done / n)), round(1000 total))``.
    """
    if progress is None:
        return None
    scale = 1000

    def stage(done: int, n: int) -> None:
        frac = min(max(done / n, 0.0), 1.0) if n else 1.0
        progress(round(scale * (before + share * frac)), round(scale * total))

    return stage


def counter(progress: Callable[[int, int], None] | None, total: int) -> Callable[[], None]:
    """``advance()``: one more of ``total`` stages done, reported to ``progress`` (if any).

    Parameters
    ----------
    progress : callable or None
        ``progress(done, total)``.
    total : int
        Number of stages.

    Returns
    -------
    callable
        ``advance()``, which reports ``(done, total)`` after counting one more stage.
    """
    done = [0]

    def advance() -> None:
        done[0] = min(done[0] + 1, total)
        if progress is not None:
            progress(done[0], total)

    if progress is not None:
        progress(0, total)
    return advance


class ProgressBar:
    """``bar(done, total)`` redraws ``label [#####.....] done/total  rate/s  ETA``.

    Parameters
    ----------
    label : str
        Text in front of the bar.
    stream : file-like, optional
        Where to draw (default ``sys.stderr``).
    width : int
        Characters of the bar.
    percent : bool
        Show ``done/total`` as a percentage and the rate in %/s (for a fraction of an interval
        rather than a count of items).

    Attributes
    ----------
    enabled : bool
        Whether anything is drawn (a terminal, or ``GEARCTL_PROGRESS=1``).
    drawn : bool
        Whether a line was drawn (then :meth:`close` ends it).
    """

    def __init__(
        self, label: str, stream: TextIO | None = None, width: int = 30, percent: bool = False
    ):
        self.label, self.width, self.percent = label, width, percent
        self.stream = stream or sys.stderr
        self.enabled = enabled(self.stream)
        self.started = time.perf_counter()
        self.first = None
        self.drawn = False

    def __call__(self, done: int, total: int) -> None:
        global _open
        if not self.enabled:
            return
        now = time.perf_counter()
        if self.first is None:  # the rate counts from the first report
            self.first = (now, done)
        t0, d0 = self.first
        rate = (done - d0) / (now - t0) if now > t0 and done > d0 else 0.0
        left = (total - done) / rate if rate > 0 else math.nan
        filled = min(int(self.width * done / total), self.width) if total else self.width
        eta = "   ... left" if math.isnan(left) else f"{left:6.1f} s left"
        if self.percent and total:
            count = f"{100 * done / total:5.1f} %"
            speed = f"{100 * rate / total:6.1f} %/s"
        else:
            count, speed = f"{done}/{total}", f"{rate:7.1f}/s"
        self.stream.write(
            f"\r{self.label} [{'#' * filled}{'.' * (self.width - filled)}] {count}  {speed}  {eta}"
        )
        self.stream.flush()
        self.drawn = True
        _open = self

    def close(self) -> None:
        """End the bar's line with the total time, when a line was drawn."""
        global _open
        if self.drawn:
            self.stream.write(f"  ({time.perf_counter() - self.started:.1f} s)\n")
            self.stream.flush()
        if _open is self:
            _open = None

    def __enter__(self) -> "ProgressBar":
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()
