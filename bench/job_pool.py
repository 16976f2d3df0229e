"""Whole jobs (populations, branches, outcome-map cells) in worker processes that stop with
the parent (the process pool of the studies in ``bench/``).

``concurrent.futures.ProcessPoolExecutor`` hands queued items to its workers ahead of time,
and a SIGTERM that ends the parent leaves the workers running them: a stopped study kept
evolving its queued populations until they were killed one by one.  Here the parent keeps
every item that has not started.  On SIGINT or SIGTERM it passes the signal on to the running
workers (``pyhybrid.evolve`` then finishes its collision, writes its checkpoint and stops, so
that a rerun resumes), waits for them, starts nothing more and raises :class:`JobsStopped`.
A worker whose parent is gone without a word (SIGKILL) sends itself SIGTERM and stops the same
way.

    results = map_jobs(evolve_one, jobs, n_jobs=2, on_result=print_line)
"""

from __future__ import annotations

import multiprocessing as mp
import os
import signal
import sys
import threading
import time
import traceback
from collections.abc import Callable, Sequence
from multiprocessing.connection import Connection, wait
from typing import Any

#: how often a worker looks whether its parent is still there [s]
PARENT_POLL_S = 0.5
_SIGNALS = (signal.SIGINT, signal.SIGTERM)


class JobsStopped(SystemExit):
    """A signal stopped :func:`map_jobs`; ``signum`` is its number, ``stopped`` the indices
    of the items that were running and were asked to stop, ``not_started`` those that never
    started.  Uncaught, it ends the script with exit status 128 + signum, as the signal
    would have (the message went to stderr)."""

    def __init__(self, signum: int, stopped: list[int], not_started: list[int]) -> None:
        super().__init__(128 + signum)
        self.signum, self.stopped, self.not_started = signum, stopped, not_started
        self.message = (f"stopped by signal {signum}: {len(stopped)} running job(s) asked "
                        f"to stop, {len(not_started)} not started (a rerun resumes populations "
                        f"from their checkpoints)")  # fmt: skip


class JobFailed(RuntimeError):
    """An item's job raised, or its worker died; the message holds the worker's traceback."""


class _Signalled(BaseException):
    def __init__(self, signum: int) -> None:
        self.signum = signum


def _raise_signalled(signum: int, frame: Any) -> None:
    raise _Signalled(signum)


def _watch_parent(parent_pid: int) -> None:
    while os.getppid() == parent_pid:
        time.sleep(PARENT_POLL_S)
    os.kill(os.getpid(), signal.SIGTERM)


def _worker(fn: Callable[[Any], Any], item: Any, conn: Connection, parent_pid: int) -> None:
    # a forked worker inherits the parent's handlers: back to Python's defaults, which the
    # job may replace with its own (evolve's checkpoint on SIGTERM)
    signal.signal(signal.SIGINT, signal.default_int_handler)
    signal.signal(signal.SIGTERM, signal.SIG_DFL)
    threading.Thread(target=_watch_parent, args=(parent_pid,), daemon=True).start()
    try:
        message: tuple[bool, Any] = (True, fn(item))
    except BaseException:  # noqa: BLE001 -- every failure goes back to the parent as text
        message = (False, traceback.format_exc())
    try:
        conn.send(message)
    except (BrokenPipeError, OSError):
        pass  # the parent is gone
    conn.close()


def map_jobs(fn: Callable[[Any], Any], items: Sequence[Any], n_jobs: int,
             on_result: Callable[[int, Any], None] | None = None) -> list[Any]:  # fmt: skip
    """``fn(item)`` for every item of ``items`` in up to ``n_jobs`` worker processes, one
    process per item; the results in the order of ``items``.  ``on_result(index, result)``
    is called as each job finishes (a progress line), in the parent.

    Raises
    ------
    ValueError
        ``n_jobs`` < 1.
    JobsStopped
        SIGINT or SIGTERM arrived: the running jobs got the same signal and were waited
        for, the others never started.
    JobFailed
        A job raised or its worker died; the other running jobs are finished first and no
        new one starts.
    """
    if isinstance(n_jobs, bool) or not isinstance(n_jobs, int) or n_jobs < 1:
        raise ValueError(f"n_jobs must be an integer >= 1, got {n_jobs!r}")
    ctx = mp.get_context("fork")
    queue = list(range(len(items)))[::-1]  # next item last
    running: dict[Connection, tuple[int, Any]] = {}  # its pipe -> (index, process)
    failure: str | None = None
    results: dict[int, Any] = {}
    main = threading.current_thread() is threading.main_thread()
    old = {s: signal.signal(s, _raise_signalled) for s in _SIGNALS} if main else {}
    try:
        while queue or running:
            while queue and failure is None and len(running) < n_jobs:
                index = queue.pop()
                receive, send = ctx.Pipe(duplex=False)
                proc = ctx.Process(target=_worker, args=(fn, items[index], send, os.getpid()),
                                   daemon=False)  # fmt: skip
                proc.start()
                send.close()
                running[receive] = (index, proc)
            if not running:
                break
            for conn in wait(list(running)):
                index, proc = running.pop(conn)
                try:
                    ok, value = conn.recv()
                except EOFError:
                    proc.join()
                    ok, value = False, f"its worker died (exit code {proc.exitcode})"
                conn.close()
                proc.join()
                if ok:
                    results[index] = value
                    if on_result is not None:
                        on_result(index, value)
                elif failure is None:
                    what = repr(items[index])
                    what = what if len(what) <= 200 else what[:200] + "..."
                    failure = f"job {index} ({what}) failed:\n{value}"
        if failure is not None:
            raise JobFailed(failure)
        return [results[i] for i in range(len(items))]
    except _Signalled as sig:
        for s, h in old.items():  # a second signal ends the parent at once
            signal.signal(s, h)
        old = {}
        stopped = sorted(index for index, _ in running.values())
        for _, proc in running.values():
            if proc.is_alive():
                os.kill(proc.pid, sig.signum)
        for conn, (_, proc) in running.items():
            proc.join()
            conn.close()
        stop = JobsStopped(sig.signum, stopped, sorted(queue))
        print(stop.message, file=sys.stderr, flush=True)
        raise stop from None
    finally:
        for s, h in old.items():
            signal.signal(s, h)
