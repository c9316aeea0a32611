"""The runs of one phase are independent simulations: run them in worker processes, one per core.

Workers are started with 'spawn' (a fresh interpreter: no FMU, ctypes or thread state inherited; the user's script
not imported again, :mod:`orchestrator.process.spawning`), once per
pipeline (:class:`WorkerPool`; starting an interpreter and its imports costs about half a second), ignore SIGINT
and SIGTERM, and stop after their current step when the parent, which receives the signal, sets the shared event.
Each run completes or fails on its own: a run that fails never cuts its siblings short, so that a phase's results
are the same whatever the number of workers and whichever run ends first.
A worker whose parent dies (SIGKILL) exits at once, so that no orphan goes on writing into a staging folder that the
next run removes.
A worker also writes its run's CSV file, so that the files of a batch are written side by side, not one after the
other in the parent.
In a sweep, a variant's runs are tasks of the sweep's dask cluster instead (:mod:`orchestrator.pipeline.cluster_pool`).
"""

from __future__ import annotations

import multiprocessing
import multiprocessing.connection
import os
import threading
from concurrent.futures import FIRST_COMPLETED, ProcessPoolExecutor, wait
from pathlib import Path
from typing import Callable, Protocol

from orchestrator.core.master import Master, RunFault, RunResult, System
from orchestrator.process.signals import blocked, ignore_in_worker
from orchestrator.process.spawning import main_not_imported_by_workers
from orchestrator.storage import digests
from orchestrator.storage.digests import Digest

_STOP = None  # the worker's copy of the parent's stop event
_DONE = None  # the parent's shared array of steps done, one slot per run


def _start_worker(stop, done) -> None:
    global _STOP, _DONE
    _STOP, _DONE = stop, done
    ignore_in_worker()
    threading.Thread(target=_exit_with_parent, name="parent-watch", daemon=True).start()


def _exit_with_parent() -> None:
    """Block on the parent's sentinel (ready when it dies), then exit without cleaning up: its results are void."""
    parent = multiprocessing.parent_process()
    if parent is not None:
        multiprocessing.connection.wait([parent.sentinel])
        os._exit(1)


def run_and_write(
    master: Master,
    csv: Path | None,
    progress: Callable[[int], None] | None = None,
    should_stop: Callable[[], str | None] | None = None,
) -> tuple[RunResult, Digest | None]:
    """Run the master, then write its CSV file (if ``csv``) in the process that ran it: the result, and the CSV's
    digest, hashed as it was written (for the process that lists the results folder)."""
    result = master.run(progress, should_stop)
    if csv is None:
        return result, None
    from orchestrator.storage.results import write_csv

    return result, write_csv(csv, result)


def recorded(csv: Path | None, written: tuple[RunResult, Digest | None]) -> RunResult:
    """A worker's result, the digest of the CSV it wrote recorded in this process."""
    result, digest = written
    if csv is not None and digest is not None:
        digests.record(csv, digest)
    return result


def _run(system: System, slot: int, csv: Path | None) -> tuple[RunResult, Digest | None]:
    def report(n: int) -> None:
        _DONE[slot] = n

    def should_stop() -> str | None:
        return "stopped" if _STOP.is_set() else None

    return run_and_write(Master(system), csv, report, should_stop)


def failed_by_itself(result: RunResult) -> bool:
    """A run that ended in a fault of its own, not one that was asked to stop."""
    return (
        not result.complete
        and result.fault is not None
        and (result.fault.instance is not None or not result.fault.cause.startswith("stopped"))
    )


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
        # made with the first worker: a spawn context's Event is a named semaphore, which starts multiprocessing's
        # resource tracker (and so does a spawned worker), a child that ignores SIGTERM; in a Jupyter kernel,
        # ipykernel's shutdown waits about 30 s for it before it stops its event loop (see ResourceTracker)
        self.stop = None
        self.done = None
        self._tracker: ResourceTracker | None = None

    def executor(self) -> ProcessPoolExecutor:
        if self._pool is None:
            if self.stop is None:
                self._tracker = ResourceTracker()
                self.stop = self._context.Event()
                self.done = self._context.Array("q", max(self.slots, 1), lock=False)  # steps done per run, by workers
            self._pool = ProcessPoolExecutor(
                max_workers=self.workers,
                mp_context=self._context,
                initializer=_start_worker,
                initargs=(self.stop, self.done),
            )
        return self._pool

    def close(self) -> None:
        if self._pool is not None:
            self._pool.shutdown(wait=True, cancel_futures=True)
            self._pool = None
        self._stop_tracker()

    def _stop_tracker(self) -> None:
        if self._tracker is not None:
            self.stop = self.done = None  # their semaphores go first, unregistered by their finalizers
            self._tracker.stop()
            self._tracker = None

    def kill(self) -> None:
        """End the workers now, whatever they run (a second signal, an error of the pipeline): each is killed and
        waited for, so that none writes into the results folder after the pipeline has given up on it."""
        if self._pool is None:
            return
        processes = list(getattr(self._pool, "_processes", {}).values())
        for process in processes:
            try:
                process.kill()
            except (OSError, ValueError):  # gone already
                pass
        for process in processes:
            process.join(timeout=10)
        self._pool.shutdown(wait=False, cancel_futures=True)
        self._pool = None
        # the tracker stays: the pool's queues may still hold semaphores, which it would unlink under them

    def run_batch(
        self,
        systems: list[System],
        progress: Callable[[int], None] | None,
        should_stop: Callable[[], str | None] | None,
        csv_files: list[Path | None],
    ) -> list[RunResult]:
        """The results in the order of ``systems``, run side by side in the workers."""
        first = self.used
        if first + len(systems) > self.slots:
            raise ValueError(f"the worker pool has {self.slots} slots, {first + len(systems)} runs asked for")
        self.used += len(systems)
        slots = list(range(first, first + len(systems)))
        executor = self.executor()
        # the workers start with the signals blocked (they ignore them once they run), and without the user's script
        with blocked(), main_not_imported_by_workers():
            futures = [executor.submit(_run, system, slot, csv) for slot, system, csv in zip(slots, systems, csv_files)]
        pending = set(futures)
        reason = None
        while pending:
            finished, pending = wait(pending, timeout=0.2, return_when=FIRST_COMPLETED)
            for future in finished:
                self.done[slots[futures.index(future)]] = future.result()[0].steps
            if progress is not None:
                progress(sum(self.done[slot] for slot in slots))
            if reason is None and should_stop is not None:
                reason = should_stop()
                if reason:
                    self.stop.set()
        results = [recorded(csv, future.result()) for future, csv in zip(futures, csv_files)]
        for result in results:
            if reason and result.fault is not None and result.fault.instance is None:
                result.fault = RunFault(None, result.fault.time, reason)  # the signal's name, which workers never see
        return results

    def __enter__(self) -> "WorkerPool":
        return self

    def __exit__(self, kind, value, traceback) -> None:
        if kind is None:
            self.close()
        else:  # the runs are given up: their workers go at once, not at the runs' stop times
            self.kill()


class ResourceTracker:
    """multiprocessing's resource tracker, when the work about to start is what starts it: it ignores SIGTERM and
    lives as long as its parent, and ipykernel's shutdown waits for its children (SIGTERM, then SIGKILL, with
    back-off: about 30 s) before it stops the kernel's event loop, so a notebook's kernel that ran workers would
    hang at shutdown. :meth:`stop` ends it again once the work is done, only if this work started it (a tracker
    the user's own processes started stays). Python 3.11's tracker, whose state is private: where it is not there,
    nothing is done."""

    def __init__(self) -> None:
        from multiprocessing import resource_tracker

        tracker = getattr(resource_tracker, "_resource_tracker", None)
        self.started_here = tracker is not None and getattr(tracker, "_fd", 0) is None

    def stop(self) -> None:
        if not self.started_here:
            return
        import gc
        from multiprocessing import resource_tracker

        gc.collect()  # the semaphores of the work, unregistered by their finalizers before the tracker goes
        stop = getattr(resource_tracker._resource_tracker, "_stop", None)
        if stop is not None:
            stop()
        self.started_here = False


class RunPool(Protocol):
    """Where a batch of runs goes: :class:`WorkerPool` (this host's processes, a run's own) or a ``ClusterPool``
    (the dask cluster of a sweep's variant, :mod:`orchestrator.pipeline.cluster_pool`). The pipeline knows a pool
    only by this; where it runs chooses which (``orchestrator.pipeline.phases.run``'s ``pool``)."""

    #: how many runs it takes at once (one or none: the runs go in the calling process instead)
    workers: int

    def run_batch(
        self,
        systems: list[System],
        progress: Callable[[int], None] | None,
        should_stop: Callable[[], str | None] | None,
        csv_files: list[Path | None],
    ) -> list[RunResult]:
        """The results in the order of ``systems``, each run's CSV written where ``csv_files`` says."""
        ...


def run_all(
    systems: list[System],
    masters: list[Master],
    workers: "int | RunPool",
    progress: Callable[[int], None] | None = None,
    should_stop: Callable[[], str | None] | None = None,
    csv_files: list[Path | None] | None = None,
) -> list[RunResult]:
    """Results in the order of ``systems``; the masters (already checked) run here when one worker suffices.
    ``csv_files``: where each run's CSV goes (written by the process that ran it), or None."""
    csv_files = csv_files or [None] * len(systems)
    pool = None if isinstance(workers, int) else workers
    count = workers if pool is None else pool.workers
    if count <= 1 or len(systems) <= 1:
        results, done = [], 0
        for master, csv in zip(masters, csv_files):
            result = recorded(
                csv,
                run_and_write(
                    master, csv, None if progress is None else (lambda n, o=done: progress(o + n)), should_stop
                ),
            )
            done += result.steps
            results.append(result)
        return results
    if pool is None:
        with WorkerPool(min(count, len(systems)), len(systems)) as own:
            return own.run_batch(systems, progress, should_stop, csv_files)
    return pool.run_batch(systems, progress, should_stop, csv_files)
