"""SIGTERM handled as SIGINT is: one line, nothing left behind, a documented status.

``kill PID`` (what a batch scheduler, ``timeout`` or a closing terminal sends) used to end
a run at once, leaving a created folder and a hidden partial file. :func:`terminating`
turns SIGTERM into :class:`Terminated`, a :class:`KeyboardInterrupt`, so every cleanup
path Ctrl-C takes -- atomic writes removing their temporary file, the outputs guard
removing folders the run created -- runs for it too; :func:`main <adcs_mj.cli.main>`
then exits with 143 (128 + SIGTERM) after ``adcs-mj COMMAND: terminated``, as it exits
with 130 after ``interrupted`` for Ctrl-C.

SIGKILL cannot be caught: what a killed run leaves (a hidden ``.NAME.PID.*`` temporary
file beside its target) is removed by the next write to that target
(:func:`adcs_mj.simulation.results.atomic_write`).
"""

from __future__ import annotations

import contextlib
import signal
import threading

__all__ = ["Terminated", "terminating", "EXIT_INTERRUPTED", "EXIT_TERMINATED", "exit_status"]

#: Exit status after Ctrl-C (SIGINT): 128 + 2.
EXIT_INTERRUPTED = 130
#: Exit status after SIGTERM: 128 + 15.
EXIT_TERMINATED = 143


class Terminated(KeyboardInterrupt):
    """SIGTERM arrived: unwinds like Ctrl-C (a ``KeyboardInterrupt``)."""


def _raise_terminated(signum, frame):
    raise Terminated()


@contextlib.contextmanager
def terminating():
    """Within the block, SIGTERM raises :class:`Terminated` (main thread only)."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    previous = signal.signal(signal.SIGTERM, _raise_terminated)
    try:
        yield
    finally:
        signal.signal(signal.SIGTERM, previous)


def exit_status(exc: KeyboardInterrupt) -> tuple[int, str]:
    """The exit status and the word for the line: ``(143, "terminated")`` or
    ``(130, "interrupted")``."""
    if isinstance(exc, Terminated):
        return EXIT_TERMINATED, "terminated"
    return EXIT_INTERRUPTED, "interrupted"
