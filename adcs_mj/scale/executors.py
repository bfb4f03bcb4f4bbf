"""Where sweep chunks run: local processes, one local process, or a Dask cluster.

Every executor offers the same three calls -- :meth:`submit` (a chunk function and its
plain-data arguments, returning a future), :meth:`wait_first` (block until at least
one future is done) and :meth:`close` -- so :func:`run_tasks` can drive any of them
with the same retry, reporting and progress logic. Chunk functions receive and return
plain data only, so a chunk computes the same numbers wherever it runs.

- :class:`ProcessExecutor` (default): ``os.cpu_count()`` worker processes
  (``spawn``), each running its chunk's batch on the calling thread. On this
  project's 2-core machine this is faster than one process with a 2-thread batch
  (``bench/bench_executors.py`` measures both): the servo's numpy work runs in
  parallel too, and the threads do not contend for one interpreter.
- :class:`InProcessExecutor`: chunks one after another in this process, each batch on
  ``workers`` threads (no start-up cost; handy for small sweeps).
- :class:`DaskExecutor`: ``address="local"`` starts a ``distributed.LocalCluster``;
  ``"tcp://HOST:PORT"`` joins a running scheduler (its workers need adcs-mj
  installed). Dask is optional (``pip install 'adcs-mj[dask]'``) and imported only here.
"""

from __future__ import annotations

import concurrent.futures as cf
import multiprocessing
import os
import sys
import traceback
from collections.abc import Callable
from dataclasses import dataclass

from adcs_mj.errors import OptionError

__all__ = ["ProcessExecutor", "InProcessExecutor", "DaskExecutor", "TaskFailure", "run_tasks",
           "make_executor", "EXECUTORS"]

#: Names of the local executors (``--executor``).
EXECUTORS = ("processes", "threads")


def _workers(workers) -> int:
    if workers is None:
        return os.cpu_count() or 1
    if isinstance(workers, bool) or not isinstance(workers, int) or workers < 1:
        raise OptionError("workers", workers, "an integer >= 1")
    return workers


def _exit_with_parent(parent_pid: int, interval_s: float = 1.0) -> None:
    """Worker initializer: end this worker when the sweep's process is gone.

    A killed parent (SIGKILL, SIGTERM) cannot shut its pool down, and a spawned worker
    blocked on its queue would otherwise run on as an orphan.
    """
    import signal
    import threading
    import time
    import warnings

    # Ctrl-C reaches the whole process group: the sweep's process answers it (cancels,
    # keeps the finished chunks, one line); a worker printing its own traceback would not
    signal.signal(signal.SIGINT, signal.SIG_IGN)

    def show(message, category, filename, lineno, file=None, line=None):
        sys.stderr.write(f"adcs-mj sweep: warning: {' '.join(str(message).split())}\n")

    warnings.showwarning = show  # one line, as the parent prints its own

    def watch():
        while True:
            time.sleep(interval_s)
            if os.getppid() != parent_pid:
                os._exit(1)

    threading.Thread(target=watch, name="adcs-mj-parent-watch", daemon=True).start()


class ProcessExecutor:
    """Local worker processes (one chunk at a time each, its batch on one thread).

    Parameters
    ----------
    workers : int, optional
        Processes; default every core.
    """

    name = "processes"
    #: Batch threads a chunk should use inside one worker.
    chunk_threads = 1

    def __init__(self, workers: int | None = None):
        self.workers = _workers(workers)
        self._pool = self._new_pool()

    def _new_pool(self) -> cf.ProcessPoolExecutor:
        # spawn: no inherited threads or MuJoCo state from the parent
        return cf.ProcessPoolExecutor(max_workers=self.workers,
                                      mp_context=multiprocessing.get_context("spawn"),
                                      initializer=_exit_with_parent, initargs=(os.getpid(),))

    def submit(self, fn: Callable, *args):
        """Run ``fn(*args)`` in a worker; returns a future."""
        try:
            return self._pool.submit(fn, *args)
        except cf.BrokenExecutor:
            # a worker died (killed, out of memory): start a fresh pool for the retries
            self._pool.shutdown(wait=False, cancel_futures=True)
            self._pool = self._new_pool()
            return self._pool.submit(fn, *args)

    def wait_first(self, futures) -> tuple[set, set]:
        """Block until one future is done: ``(done, not_done)``."""
        done, not_done = cf.wait(futures, return_when=cf.FIRST_COMPLETED)
        return set(done), set(not_done)

    def close(self, cancel: bool = False) -> None:
        """Stop the workers (``cancel``: now, dropping every chunk not finished)."""
        procs = list((getattr(self._pool, "_processes", None) or {}).values())
        self._pool.shutdown(wait=not cancel, cancel_futures=cancel)
        if cancel:
            # an interrupted sweep keeps only finished chunks: do not wait for the rest
            for proc in procs:
                if proc.is_alive():
                    proc.terminate()

    def describe(self) -> dict:
        return {"executor": self.name, "workers": self.workers,
                "rollout_threads_per_chunk": self.chunk_threads}


class InProcessExecutor(ProcessExecutor):
    """Chunks one after another in this process, each batch on ``workers``
    threads (a background thread runs them, so finished chunks are saved as they come)."""

    name = "threads"

    def __init__(self, workers: int | None = None):
        self.workers = _workers(workers)
        self.chunk_threads = self.workers
        self._pool = cf.ThreadPoolExecutor(max_workers=1)

    def submit(self, fn: Callable, *args):
        return self._pool.submit(fn, *args)


class DaskExecutor:
    """A Dask cluster: a local one started here, or a running scheduler.

    Parameters
    ----------
    address : str
        ``"local"`` or ``"tcp://HOST:PORT"``.
    workers : int, optional
        Workers of a local cluster (default every core; one thread each).
    processes : bool
        Local cluster with worker processes (default) or threads in this process.

    Raises
    ------
    OptionError
        If dask[distributed] is not installed, or the address is neither.
    """

    name = "dask"
    chunk_threads = 1

    def __init__(self, address: str = "local", *, workers: int | None = None,
                 processes: bool = True):
        try:
            import distributed
        except ImportError:
            raise OptionError("address", address, "an installed dask[distributed] "
                                "(pip install 'adcs-mj[dask]')") from None
        self._distributed = distributed
        self.address = address
        self._cluster = None
        if address == "local":
            self.workers = _workers(workers)
            self._cluster = distributed.LocalCluster(
                n_workers=self.workers, threads_per_worker=1, processes=processes,
                dashboard_address=None)
            self._client = distributed.Client(self._cluster)
        elif address.startswith(("tcp://", "tls://")):
            try:
                self._client = distributed.Client(address, timeout="10s")
            except OSError as exc:
                raise OptionError("address", address,
                                    f"a reachable Dask scheduler ({exc})") from None
            self.workers = max(1, sum(w.get("nthreads", 1) for w in
                                      self._client.scheduler_info()["workers"].values()))
        else:
            raise OptionError("address", address, "'local' or a scheduler address "
                                "tcp://HOST:PORT")

    def submit(self, fn: Callable, *args):
        return self._client.submit(fn, *args, pure=False)

    def wait_first(self, futures) -> tuple[set, set]:
        res = self._distributed.wait(list(futures), return_when="FIRST_COMPLETED")
        return set(res.done), set(res.not_done)

    def close(self, cancel: bool = False) -> None:
        if cancel:
            try:
                self._client.cancel(list(self._client.futures.values()))
            except Exception:  # noqa: BLE001 - closing must not fail
                pass
        self._client.close()
        if self._cluster is not None:
            self._cluster.close()

    def describe(self) -> dict:
        return {"executor": self.name, "address": self.address, "workers": self.workers,
                "rollout_threads_per_chunk": self.chunk_threads}


def make_executor(name: str = "processes", *, workers: int | None = None,
                  dask: str | None = None):
    """The executor of the command line: ``--dask ADDRESS`` wins over ``--executor``."""
    if dask is not None:
        try:
            return DaskExecutor(dask, workers=workers)
        except OptionError as exc:  # name this function's parameter, not the class's
            if exc.option != "address":
                raise
            raise OptionError("dask", exc.value, exc.allowed) from None
    if name == "processes":
        return ProcessExecutor(workers)
    if name == "threads":
        return InProcessExecutor(workers)
    raise OptionError("name", name, f"one of {list(EXECUTORS)}")


@dataclass(frozen=True)
class TaskFailure:
    """A task that failed on every attempt.

    Attributes
    ----------
    task_id : object
        The task's key.
    attempts : int
        How many times it ran.
    error : str
        ``Type: message`` of the last failure.
    traceback : str
        Its formatted traceback (as far as the executor passes it on).
    """

    task_id: object
    attempts: int
    error: str
    traceback: str


def _describe_exc(exc: BaseException) -> tuple[str, str]:
    tb = "".join(traceback.format_exception(type(exc), exc, exc.__traceback__))
    return f"{type(exc).__name__}: {exc}", tb


def run_tasks(executor, fn: Callable, tasks: dict, *, retries: int = 2,
              on_done: Callable | None = None, on_retry: Callable | None = None
              ) -> list[TaskFailure]:
    """Run ``fn(*tasks[key])`` for every key; retry failures; report the rest.

    Parameters
    ----------
    executor : ProcessExecutor, InProcessExecutor or DaskExecutor
    fn : callable
        A module-level function (picklable) of plain-data arguments.
    tasks : dict
        ``{key: args tuple}``, keys sortable (the failures come back in key order).
    retries : int
        Further attempts after a failure.
    on_done : callable, optional
        ``on_done(key, result)`` as each task finishes (in the calling thread: save
        the result here).
    on_retry : callable, optional
        ``on_retry(key, attempt, error)`` before a retry.

    Returns
    -------
    list of TaskFailure
        Tasks that failed ``retries + 1`` times (in key order).

    Notes
    -----
    On ``KeyboardInterrupt`` the chunks not started are cancelled and the interrupt
    propagates; whatever ``on_done`` saved stays.
    """
    if isinstance(retries, bool) or not isinstance(retries, int) or retries < 0:
        raise OptionError("retries", retries, "an integer >= 0")
    running = {}
    for key, args in tasks.items():
        running[executor.submit(fn, *args)] = (key, 1)
    failures = []
    try:
        while running:
            done, _ = executor.wait_first(set(running))
            interrupt = None
            # save every finished chunk before acting on an interrupt among them
            for fut in sorted(done, key=lambda f: running[f][0]):
                key, attempt = running.pop(fut)
                try:
                    result = fut.result()
                except Exception as exc:  # noqa: BLE001 - reported, never dropped
                    error, tb = _describe_exc(exc)
                    if attempt <= retries:
                        if on_retry is not None:
                            on_retry(key, attempt, error)
                        running[executor.submit(fn, *tasks[key])] = (key, attempt + 1)
                    else:
                        failures.append(TaskFailure(key, attempt, error, tb))
                    continue
                except BaseException as exc:  # KeyboardInterrupt inside a task
                    interrupt = exc
                    continue
                if on_done is not None:
                    on_done(key, result)
            if interrupt is not None:
                raise interrupt
    except BaseException:
        executor.close(cancel=True)
        raise
    return sorted(failures, key=lambda f: f.task_id)
