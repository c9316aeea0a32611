"""The runs of one phase are independent simulations: run them in worker processes, one per core.

Workers are started with 'spawn' (a fresh interpreter: no FMU, ctypes or thread state inherited), once per
pipeline (:class:`WorkerPool`; starting an interpreter and its imports costs about half a second), ignore SIGINT
and SIGTERM, and stop after their current step when the parent, which receives the signal, sets the shared event.
A worker whose parent dies (SIGKILL) exits at once, so that no orphan goes on writing into a staging folder that the
next run removes.
A worker also writes its run's CSV file, so that the files of a batch are written side by side, not one after the
other in the parent.
"""

from __future__ import annotations

import multiprocessing
import multiprocessing.connection
import os
import signal
import threading
from concurrent.futures import FIRST_COMPLETED, ProcessPoolExecutor, wait
from pathlib import Path
from typing import Callable

from .master import Master, RunFault, RunResult, System

_STOP = None  # the worker's copy of the parent's stop event
_DONE = None  # the parent's shared array of steps done, one slot per run


def _start_worker(stop, done) -> None:
    global _STOP, _DONE
    _STOP, _DONE = stop, done
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    signal.signal(signal.SIGTERM, signal.SIG_IGN)
    threading.Thread(target=_exit_with_parent, name="parent-watch", daemon=True).start()


def _exit_with_parent() -> None:
    """Block on the parent's sentinel (ready when it dies), then exit without cleaning up: its results are void."""
    parent = multiprocessing.parent_process()
    if parent is not None:
        multiprocessing.connection.wait([parent.sentinel])
        os._exit(1)


def _run(system: System, slot: int, csv: Path | None) -> RunResult:
    def report(n: int) -> None:
        _DONE[slot] = n

    result = Master(system).run(report, should_stop=lambda: "stopped" if _STOP.is_set() else None)
    if csv is not None:
        from .results import write_csv

        write_csv(csv, result)
    return result


def default_workers() -> int:
    return len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else (os.cpu_count() or 1)


class WorkerPool:
    """Worker processes for the runs of a whole pipeline (``slots``: how many runs it will hand out in all).

    Started when first needed, so that a pipeline whose batches are all single runs starts none."""

    def __init__(self, workers: int, slots: int) -> None:
        self.workers, self.slots = workers, slots
        self.used = 0  # slots handed out so far
        self._pool: ProcessPoolExecutor | None = None
        self._context = multiprocessing.get_context("spawn")
        self.stop = self._context.Event()
        self.done = self._context.Array("q", max(slots, 1), lock=False)  # steps done per run, written by workers

    def executor(self) -> ProcessPoolExecutor:
        if self._pool is None:
            self._pool = ProcessPoolExecutor(max_workers=self.workers, mp_context=self._context,
                                             initializer=_start_worker, initargs=(self.stop, self.done))  # fmt: skip
        return self._pool

    def close(self) -> None:
        if self._pool is not None:
            self._pool.shutdown(wait=True, cancel_futures=True)
            self._pool = None

    def __enter__(self) -> "WorkerPool":
        return self

    def __exit__(self, *exc) -> None:
        self.close()


def run_all(systems: list[System], masters: list[Master], workers: int | WorkerPool,
            progress: Callable[[int], None] | None = None,
            should_stop: Callable[[], str | None] | None = None,
            csv_files: list[Path | None] | None = None) -> list[RunResult]:  # fmt: skip
    """Results in the order of ``systems``; the masters (already checked) run here when one worker suffices.
    ``csv_files``: where each run's CSV goes (written by the process that ran it), or None."""
    csv_files = csv_files or [None] * len(systems)
    pool = workers if isinstance(workers, WorkerPool) else None
    count = pool.workers if pool is not None else workers
    if count <= 1 or len(systems) <= 1:
        results, done = [], 0
        for master, csv in zip(masters, csv_files):
            result = master.run(None if progress is None else (lambda n, o=done: progress(o + n)), should_stop)
            if csv is not None:
                from .results import write_csv

                write_csv(csv, result)
            done += result.steps
            results.append(result)
            if not result.complete:
                break
        return results
    own_pool = pool is None
    if own_pool:
        pool = WorkerPool(min(count, len(systems)), len(systems))
    try:
        return _in_workers(pool, systems, progress, should_stop, csv_files)
    finally:
        if own_pool:
            pool.close()


def _in_workers(pool: WorkerPool, systems: list[System], progress: Callable[[int], None] | None,
                should_stop: Callable[[], str | None] | None, csv_files: list[Path | None]) -> list[RunResult]:
    first = pool.used
    if first + len(systems) > pool.slots:
        raise ValueError(f"the worker pool has {pool.slots} slots, {first + len(systems)} runs asked for")
    pool.used += len(systems)
    slots = list(range(first, first + len(systems)))
    executor = pool.executor()
    futures = [executor.submit(_run, system, slot, csv) for slot, system, csv in zip(slots, systems, csv_files)]
    pending = set(futures)
    reason = None
    while pending:
        finished, pending = wait(pending, timeout=0.2, return_when=FIRST_COMPLETED)
        for future in finished:
            pool.done[slots[futures.index(future)]] = future.result().steps
        if progress is not None:
            progress(sum(pool.done[slot] for slot in slots))
        if reason is None and should_stop is not None:
            reason = should_stop()
            if reason:
                pool.stop.set()
    results = [future.result() for future in futures]
    for result in results:
        if reason and result.fault is not None and result.fault.instance is None:
            result.fault = RunFault(None, result.fault.time, reason)  # the signal's name, which workers never see
    return results
