"""A sweep's variants on a dask.distributed cluster: a local one started here, or a running scheduler's.

Every worker is asked for its code's identity first; one that runs other code than this command is refused (said
in one line, naming it) and is given none of the variants or their runs. Each distinct file the variants read is
sent to the cluster once (scattered); a variant's task gets its snapshot and those bytes. A cluster lost on the way
(the scheduler gone, the connection cut) ends the sweep as a fault: the rows already back are kept, the others are
marked lost, and the sweep's table is written.
"""

from __future__ import annotations

import sys
import time
import uuid
from pathlib import Path
from typing import Any, Callable

from orchestrator.errors import one_line
from orchestrator.sweep.file import Sweep, variant_id
from orchestrator.sweep.variant import LOST, TIMING, prepare_worker, run_variant


def _start(scheduler: str | None, workers: int | None):
    """The client, and the local cluster it was started on (None for a running scheduler's)."""
    from dask.distributed import Client, LocalCluster

    from orchestrator.pipeline.parallel import default_workers
    from orchestrator.process.signals import blocked
    from orchestrator.process.spawning import main_not_imported_by_workers

    cluster = None
    # the cluster's processes start with SIGINT and SIGTERM blocked (the sweep stops them), and without the user's
    # script (a script that sweeps needs no __main__ guard)
    with blocked(), main_not_imported_by_workers():
        if scheduler is None:
            import dask

            from orchestrator.process.owners import make_temporary

            # its scratch space (dask leaves dask-scratch-space behind, in the client's process and the workers')
            # in a folder of this process's, removed after
            scratch = make_temporary("phri-dask-")
            # a worker is sent a task only when it has a thread free (dask's default, 1.1, sends a one-thread
            # worker two): the runs of a variant then go to the worker that is free, not behind another run. And
            # no statistical profiler in the workers: it samples the running task's stack every 10 ms for the
            # dashboard, which this cluster does not have, and made a step loop a fifth slower (87-95 against
            # 70-72 µs a step, measured alternating)
            with dask.config.set(
                {
                    "distributed.scheduler.worker-saturation": 1.0,
                    "distributed.worker.profile.enabled": False,
                    "temporary-directory": str(scratch),
                }
            ):
                cluster = LocalCluster(
                    n_workers=workers or default_workers(),
                    threads_per_worker=1,
                    processes=True,
                    dashboard_address=None,
                    host="127.0.0.1",
                    local_directory=str(scratch),
                    # its scheduler's HTTP routes (health, metrics) on a free loopback port: by
                    # default on 8787, and a second sweep on the machine warned that it was taken
                    scheduler_kwargs={"dashboard": False, "dashboard_address": "127.0.0.1:0"},
                )
                cluster.phri_scratch = scratch
        client = Client(cluster if cluster is not None else scheduler)
    return client, cluster


def allowed_workers(client, code: dict[str, Any]) -> tuple[list[str], dict[str, dict[str, Any]]]:
    """The workers that run this command's code, and every worker's code identity; each other one is said, in one
    line, and refused."""
    from orchestrator.pipeline.provenance import code_identity, code_summary

    identities = client.run(code_identity)
    for address, identity in sorted(identities.items()):
        if identity.get("digest") != code["digest"]:
            print(
                f"note: worker {address} runs other code ({code_summary(identity)}) than this command "
                f"({code_summary(code)}); refused: it runs none of the variants",
                file=sys.stderr,
            )
    allowed = sorted(address for address, identity in identities.items() if identity.get("digest") == code["digest"])
    return allowed, identities


def run_on_cluster(
    sweep: Sweep,
    out: Path,
    scheduler: str | None,
    workers: int | None,
    progress: bool,
    verbose,
    taken: list,
    todo: list[int],
    rows: dict[int, dict[str, Any]],
    claim: Callable[[], None],
    should_stop=None,
) -> dict[str, Any]:
    """Run the variants ``todo`` (their snapshots ``taken``), each row into ``rows`` as it comes back; the timing
    for sweep.json. ``claim`` makes the folder the sweep's once a cluster is there."""
    from dask.distributed import Event
    from dask.distributed import wait as wait_for

    from orchestrator.pipeline.parallel import ResourceTracker
    from orchestrator.pipeline.provenance import code_identity, store_name
    from orchestrator.progress import Progress
    from orchestrator.sweep.variant import refused_row

    timing: dict[str, Any] = {}
    code = code_identity()
    tracker = ResourceTracker()  # a local cluster's processes start multiprocessing's tracker: stopped after
    client, cluster = _start(scheduler, workers)
    stop_name = f"phri-cosim-sweep-stop-{uuid.uuid4().hex}"
    stop_event = Event(stop_name, client=client)
    futures: dict[Any, int] = {}
    gone = False  # the scheduler lost: nothing more is asked of it
    try:
        client.wait_for_workers(1)  # an existing cluster's workers may still be joining; none runs without one
        claim()
        allowed, identities = allowed_workers(client, code)
        timing["workers"], timing["workers_refused"] = len(allowed), len(identities) - len(allowed)
        if not allowed:  # every variant's row says why it did not run
            address, identity = sorted(identities.items())[0]
            for index in todo:
                rows[index] = refused_row(
                    {"variant": variant_id(index), **sweep.variants[index]}, address, identity, code
                )
            return timing
        started = time.perf_counter()  # the workers' preparation is part of the sweep's time, not a variant's
        fmus = {
            store_name(path, snap.files[path]): snap.blobs[snap.files[path]]
            for snap in taken
            for path in snap.fmus.values()
            if path in snap.files
        }
        client.run(prepare_worker, fmus, code, workers=allowed)
        timing["worker_setup_s"] = time.perf_counter() - started
        shas = sorted({sha for index in todo for sha in taken[index].files.values()})
        blobs = dict(zip(shas, client.scatter([_blob(taken, sha) for sha in shas], workers=allowed)))
        for index in todo:
            snapshot = taken[index]
            future = client.submit(
                run_variant,
                snapshot.without_blobs(),
                {sha: blobs[sha] for sha in set(snapshot.files.values())},
                str(out / "variants" / variant_id(index)),
                sweep.variants[index],
                index,
                code,
                str(out),
                stop_name,
                allowed,
                workers=allowed,
                allow_other_workers=False,
                key=f"{sweep.name}-{variant_id(index)}-{uuid.uuid4().hex[:8]}",
                pure=False,
            )
            futures[future] = index
        bar = Progress(len(sweep.variants), sweep.name, not progress, unit="variant")
        bar(len(rows))
        pending, stop_sent = set(futures), False
        try:
            while pending:
                if not stop_sent and should_stop is not None and should_stop():
                    stop_event.set()  # the running variants stop after their step, the others do not begin
                    stop_sent = True
                try:
                    finished, pending = wait_for(pending, timeout=0.25, return_when="FIRST_COMPLETED")
                except TimeoutError:
                    if client.status != "running":
                        raise ConnectionError(f"the client is {client.status}") from None
                    continue
                for future in finished:
                    index = futures[future]
                    rows[index] = _row_of(future, sweep, index)
                    bar(len(rows))
                    if verbose is not None:
                        row = rows[index]
                        verbose(f"{row['variant']}: {row['status']} {row.get('error', '')}".strip())
        except Exception as error:  # noqa: BLE001 - the cluster is gone: the rows back are kept, the others lost
            gone = True
            lost = f"lost with the cluster ({type(error).__name__}: {one_line(str(error), 160)})"
            for index in todo:
                if index not in rows:
                    rows[index] = {"variant": variant_id(index), **sweep.variants[index], "status": LOST, "error": lost}
        bar.close()
        timing["seconds"] = time.perf_counter() - started
        timing["variants_per_second"] = len(todo) / timing["seconds"]
        timing.update(_overheads([rows[i].pop(TIMING) for i in todo if TIMING in rows.get(i, {})]))
    except BaseException:  # a second signal, an error: the variants still running stop at their next step
        if not gone:
            try:
                stop_event.set()
            except Exception:  # noqa: BLE001, S110 - a cluster already gone stops nothing
                pass
            gone = True  # the event stays set for them: not cleared at the close
        raise
    finally:
        _close(client, cluster, None if gone else stop_event)
        tracker.stop()
    return timing


def _blob(taken: list, sha: str) -> bytes:
    return next(snap.blobs[sha] for snap in taken if snap.blobs and sha in snap.blobs)


def _row_of(future, sweep: Sweep, index: int) -> dict[str, Any]:
    """A variant's row as its task gave it, or, where the task failed (its worker lost), one that says so."""
    try:
        return future.result()
    except Exception as error:  # noqa: BLE001 - a worker lost: the variant's row says so
        return {
            "variant": variant_id(index),
            **sweep.variants[index],
            "status": "error",
            "error": f"{type(error).__name__}: {error}",
        }


def _overheads(runs: list[dict[str, Any]]) -> dict[str, Any]:
    """What a variant costs beyond stepping its simulations (sweep.json)."""
    if not runs:
        return {}
    overheads = [r["variant_s"] - r["stepping_s"] for r in runs]
    cpu_overheads = [r["variant_cpu_s"] - r["stepping_cpu_s"] for r in runs]
    return {
        "variant_s": {"mean": sum(r["variant_s"] for r in runs) / len(runs), "max": max(r["variant_s"] for r in runs)},
        "stepping_s": {"mean": sum(r["stepping_s"] for r in runs) / len(runs)},
        "overhead_s": {"mean": sum(overheads) / len(overheads), "max": max(overheads)},
        "overhead_cpu_s": {"mean": sum(cpu_overheads) / len(runs), "max": max(cpu_overheads)},
        "run_tasks": sum(r["run_tasks"] for r in runs),
    }


def _close(client, cluster, stop_event) -> None:
    """Let the cluster go, whatever state it is in. With its scheduler gone (``stop_event`` None) nothing is asked
    of it: a client that lost its scheduler tries to reconnect for half a minute (dask's connect timeout), and says
    so in a log line of its own, which the sweep's one line has already said."""
    import logging

    if stop_event is None:
        logging.getLogger("distributed.client").setLevel(logging.CRITICAL)
    steps = ([stop_event.clear] if stop_event is not None else []) + [lambda: client.close(timeout=2)]
    for step in steps + ([cluster.close] if cluster is not None else []):
        try:
            step()
        except Exception:  # noqa: BLE001, S110 - gone already
            pass
    scratch = getattr(cluster, "phri_scratch", None)
    if scratch is not None:  # the scratch folder made for it: its workers are gone
        import shutil

        shutil.rmtree(scratch, ignore_errors=True)
