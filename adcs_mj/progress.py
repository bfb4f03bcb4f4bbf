"""Progress on stderr for long work, silenced with ``quiet=True`` (the CLI's ``--quiet``)."""

from __future__ import annotations

import sys
import time

__all__ = ["Progress"]


class Progress:
    """A minimal progress reporter: ``with Progress("sweep", total=10) as p: p.advance()``.

    Parameters
    ----------
    label : str
        What is being done, printed before each update.
    total : int or float, optional
        Amount of work; enables percent and ETA. Units of unequal cost are advanced by
        their cost (``advance(3.5)``), so that the ETA, which assumes the rest goes at
        the pace so far, is right; a float total shows percent only.
    quiet : bool
        Print nothing.
    min_interval_s : float
        Least time between two printed updates, s.
    """

    def __init__(self, label: str, total: int | None = None, *, quiet: bool = False,
                 min_interval_s: float = 0.5):
        self.label = label
        self.total = total
        self.quiet = quiet
        self.done = 0
        self.min_interval_s = min_interval_s
        self._t0 = time.monotonic()
        # stay silent for short work: the first update waits one interval
        self._last = self._t0
        self._printed = False

    def __enter__(self) -> Progress:
        return self

    def __exit__(self, *exc) -> None:
        if exc[0] is None:
            self.finish()

    def log(self, message: str) -> None:
        """Print one line on stderr (unless quiet)."""
        if not self.quiet:
            sys.stderr.write(f"[{self.label}] {message}\n")
            sys.stderr.flush()

    def advance(self, n: float = 1, note: str = "") -> None:
        """Record ``n`` more units done and print an update if enough time has passed."""
        self.done += n
        now = time.monotonic()
        if self.quiet or now - self._last < self.min_interval_s:
            # the closing 100 % line is printed only for work long enough to have shown
            # progress before
            if not (self.done >= self.total and self._printed):
                return
        self._last = now
        elapsed = now - self._t0
        if self.total:
            eta = elapsed / self.done * (self.total - self.done) if self.done else float("nan")
            eta = max(eta, 0.0)
            pct = min(100.0, 100 * self.done / self.total)
            if isinstance(self.total, int) and isinstance(self.done, int):
                msg = f"{self.done}/{self.total} ({pct:.0f} %), ETA {eta:.0f} s"
            else:
                msg = f"{pct:.0f} %, ETA {eta:.0f} s"
        else:
            msg = f"{self.done} done, {elapsed:.1f} s"
        self._printed = True
        self.log(f"{msg} {note}".rstrip())

    def finish(self) -> None:
        """Print the total elapsed time (only for work that printed updates)."""
        elapsed = time.monotonic() - self._t0
        if elapsed >= self.min_interval_s:
            self.log(f"finished in {elapsed:.1f} s")
