"""The runs of one phase are independent simulations: run them in worker processes, one per core.

Workers are started with 'spawn' (a fresh interpreter: no FMU, ctypes or thread state inherited), ignore SIGINT and
SIGTERM, and stop after their current step when the parent, which receives the signal, sets the shared event.
"""

from __future__ import annotations

import multiprocessing
import os
import signal
from concurrent.futures import FIRST_COMPLETED, ProcessPoolExecutor, wait
from typing import Callable

from .master import Master, RunFault, RunResult, System

_STOP = None  # the worker's copy of the parent's stop event
_DONE = None  # the parent's shared array of steps done, one slot per run


def _start_worker(stop, done) -> None:
    global _STOP, _DONE
    _STOP, _DONE = stop, done
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    signal.signal(signal.SIGTERM, signal.SIG_IGN)


def _run(system: System, slot: int) -> RunResult:
    def report(n: int) -> None:
        _DONE[slot] = n

    return Master(system).run(report, should_stop=lambda: "stopped" if _STOP.is_set() else None)


def default_workers() -> int:
    return len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else (os.cpu_count() or 1)


def run_all(systems: list[System], masters: list[Master], workers: int,
            progress: Callable[[int], None] | None = None,
            should_stop: Callable[[], str | None] | None = None) -> list[RunResult]:  # fmt: skip
    """Results in the order of ``systems``; the masters (already checked) run here when one worker suffices."""
    if workers <= 1 or len(systems) <= 1:
        results, done = [], 0
        for master in masters:
            result = master.run(None if progress is None else (lambda n, o=done: progress(o + n)), should_stop)
            done += result.steps
            results.append(result)
            if not result.complete:
                break
        return results
    context = multiprocessing.get_context("spawn")
    stop = context.Event()
    done = context.Array("q", len(systems), lock=False)  # steps done per run, written by the workers
    reason = None
    with ProcessPoolExecutor(max_workers=min(workers, len(systems)), mp_context=context, initializer=_start_worker,
                             initargs=(stop, done)) as pool:  # fmt: skip
        futures = [pool.submit(_run, system, slot) for slot, system in enumerate(systems)]
        pending = set(futures)
        while pending:
            finished, pending = wait(pending, timeout=0.2, return_when=FIRST_COMPLETED)
            for future in finished:
                done[futures.index(future)] = future.result().steps
            if progress is not None:
                progress(sum(done))
            if reason is None and should_stop is not None:
                reason = should_stop()
                if reason:
                    stop.set()
        results = [future.result() for future in futures]
    for result in results:
        if reason and result.fault is not None and result.fault.instance is None:
            result.fault = RunFault(None, result.fault.time, reason)  # the signal's name, which workers never see
    return results
