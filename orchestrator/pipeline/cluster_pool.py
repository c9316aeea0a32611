"""The runs of a sweep's variant as tasks of the dask cluster that runs the variant (:class:`ClusterPool`), and
how such a run learns that the sweep was told to stop (:class:`ClusterStop`)."""

from __future__ import annotations

from pathlib import Path
from typing import Callable

from orchestrator.core.master import Master, RunResult, System
from orchestrator.pipeline.parallel import recorded, run_and_write
from orchestrator.storage.digests import Digest


class ClusterStop:
    """``should_stop`` of a run in a dask task: asks the cluster's event ``sweep`` (the sweep was told to stop), at
    most every ``every`` seconds (each question is a round trip to the scheduler; the master asks after every
    step)."""

    def __init__(self, sweep: str | None, every: float = 0.2) -> None:
        self.names = {sweep: "stopped with the sweep"} if sweep is not None else {}
        self.every = every
        self._events = None
        self._next = 0.0
        self.reason: str | None = None

    def __call__(self) -> str | None:
        import time

        if self.reason is not None or not self.names:
            return self.reason
        now = time.monotonic()
        if now < self._next:
            return None
        self._next = now + self.every
        return self.ask()

    def ask(self) -> str | None:
        """The events asked now, whenever they were last asked."""
        if self.reason is not None or not self.names:
            return self.reason
        if self._events is None:
            from dask.distributed import Event

            self._events = [(Event(name), reason) for name, reason in self.names.items()]
        for event, reason in self._events:
            if event.is_set():
                self.reason = reason
                break
        return self.reason


def _run_task(
    system: System, csv: Path | None, sweep_stop: str | None = None
) -> tuple[tuple[RunResult, Digest | None], float, float]:
    """One run as a task of a dask cluster (:class:`ClusterPool`): the result, and the task's own wall and CPU
    seconds (its thread's)."""
    import time

    from orchestrator.core.fmi.archive import keep_extractions

    started, cpu_started = time.perf_counter(), time.thread_time()
    keep_extractions()  # the worker's FMU extractions, made once (the sweep prepares them ahead)
    written = run_and_write(Master(system), csv, None, ClusterStop(sweep_stop))
    return written, time.perf_counter() - started, time.thread_time() - cpu_started


class ClusterPool:
    """The runs of a batch as tasks of the dask cluster that runs the calling task (a sweep's variant), on that
    task's own host, where its staging folder is: the workers then share the variants' runs, not whole variants,
    so that 9 variants of 2 runs keep 2 workers busy to the end (18 tasks), not for 5 rounds of 9.

    The calling task leaves the worker's thread pool while its runs go on (``secede``), so that its slot runs
    them, and rejoins it after. Runs are asked for first (priority) so that a worker finishes the variants it has
    started before it starts more. Made inside a dask task only."""

    def __init__(self, sweep_stop: str | None = None, allowed: list[str] | None = None) -> None:
        from urllib.parse import urlparse

        from dask.distributed import get_client, get_worker

        self.client = get_client()
        self.host = urlparse(get_worker().address).hostname
        # the workers on this host that may run the sweep's runs (those running its code); all of them if not said
        self.targets = [
            address
            for address in self.client.nthreads()
            if urlparse(address).hostname == self.host and (allowed is None or address in allowed)
        ]
        self.workers = sum(n for address, n in self.client.nthreads().items() if address in self.targets)
        self.waited = 0.0  # s the calling task waited for its runs (their queue and their work)
        self.run_seconds = 0.0  # s the runs took in their own tasks, their CSV files included
        self.run_cpu = 0.0  # s of CPU the runs' tasks took
        self.tasks = 0
        self.sweep_stop = sweep_stop  # the name of the sweep's stop event

    def run_batch(
        self,
        systems: list[System],
        progress: Callable[[int], None] | None,
        should_stop: Callable[[], str | None] | None,
        csv_files: list[Path | None],
    ) -> list[RunResult]:
        """The results in the order of ``systems`` (progress and stop are the sweep's: per variant, not per run)."""
        import time

        from dask.distributed import rejoin, secede
        from dask.distributed import wait as wait_for_all

        started = time.perf_counter()
        secede()  # first: the scheduler then sees this worker's slot free when it places the runs
        futures = []
        try:
            futures = [
                self.client.submit(
                    _run_task,
                    system,
                    csv,
                    self.sweep_stop,
                    workers=self.targets,
                    allow_other_workers=False,
                    priority=1,
                    pure=False,
                )
                for system, csv in zip(systems, csv_files)
            ]
            self.tasks += len(futures)
            done = self.client.gather(futures)
        except BaseException:
            if futures:
                wait_for_all(futures)  # the others finish before the staging folder they write into is removed
            raise
        finally:
            rejoin()
            self.waited += time.perf_counter() - started
        self.run_seconds += sum(seconds for _, seconds, _ in done)
        self.run_cpu += sum(cpu for _, _, cpu in done)
        return [recorded(csv, written) for (written, _, _), csv in zip(done, csv_files)]
