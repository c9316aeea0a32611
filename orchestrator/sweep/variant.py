"""A sweep's variant as a task of the dask cluster: run from the snapshot the sweep took of it (the scenario as
validated on the client, every file it reads as bytes), in whatever directory and on whatever host the worker
runs, and refused where the worker runs other code than the sweep.

The variant's results and ``row.json`` (with the key the row is valid for) go to its folder through a staging
folder of its own, inside the sweep's folder, whose lock the sweep holds; a variant whose pipeline could not run to
its end (a worker or scheduler lost under it, an error of the program) commits nothing: no folder without its
metrics.
"""

from __future__ import annotations

import dataclasses
import time
from pathlib import Path
from typing import Any

from orchestrator.pipeline.provenance import Snapshot
from orchestrator.sweep.file import CONTROLLERS, variant_id

#: a row's timing, handed back by the worker and gathered in sweep.json, never written to sweep.csv
TIMING = "_timing"
#: what a row in row.json is valid for (the variant's snapshot's key), never written to sweep.csv
KEY = "_key"
#: the status of a variant the sweep's stop ended, of one it never began, and of one the cluster was lost under
STOPPED, NOT_RUN, LOST = "stopped", "not run", "lost"


def worker_address() -> str:
    """The address of the dask worker this runs in."""
    from dask.distributed import get_worker

    return get_worker().address


def refused_row(row: dict[str, Any], address: str, identity: dict[str, Any], client: dict[str, Any]) -> dict[str, Any]:
    """The row of a variant a worker refused to run: it runs other code than the sweep."""
    from orchestrator.pipeline.provenance import code_summary

    return {
        **row,
        "status": "error",
        "error": f"refused: worker {address} runs other code "
        f"({code_summary(identity)}) than the sweep ({code_summary(client)})",
    }


def run_variant(
    snapshot: Snapshot,
    blobs: dict[str, bytes],
    out: str,
    values: dict[str, Any],
    index: int,
    code: dict[str, Any],
    owner: str | None = None,
    stop: str | None = None,
    workers: list[str] | None = None,
) -> dict[str, Any]:
    """One task: the variant's pipeline from its ``snapshot`` (with its files' ``blobs``), in this worker process,
    with the FMUs extracted once per worker; its runs are tasks of their own when the cluster has more than one of
    the ``workers`` (those running the sweep's ``code``) on this host. ``stop``: the name of the sweep's stop event;
    a variant that finds it set when it begins does not run (status 'not run')."""
    from orchestrator.core.fmi.archive import keep_extractions
    from orchestrator.pipeline import phases as pipeline
    from orchestrator.pipeline import provenance
    from orchestrator.pipeline.cluster_pool import ClusterPool, ClusterStop
    from orchestrator.storage.locks import held, lock_path, quiet_notes
    from orchestrator.storage.outputs import OutputFolder
    from orchestrator.storage.results import write_json

    row: dict[str, Any] = {"variant": variant_id(index), **values}
    if provenance.code_digest() != code["digest"]:  # before anything: its numbers would not be the sweep's
        return refused_row(row, worker_address(), provenance.code_identity(), code)
    keep_extractions()
    if owner is not None:  # a variant of a sweep, which has said once what its folder's locks are
        quiet_notes()
    started, cpu_started = time.perf_counter(), time.thread_time()
    stepping = stepping_cpu = 0.0
    pool = None
    should_stop = ClusterStop(stop)
    if should_stop.ask() is not None:
        return not_run(row, "before it began")
    snapshot = dataclasses.replace(snapshot, blobs=blobs)
    try:
        pool = ClusterPool(stop, workers)
        about = {"command": "sweep", "variant": variant_id(index)}
        with OutputFolder(Path(out), owner=owner and Path(owner), about=about) as folder:
            outcome = pipeline.run(
                snapshot.scenario, folder, should_stop=should_stop, figures=False, pool=pool, snapshot=snapshot
            )
            if pipeline.stopped_before_start(outcome, should_stop):  # its folder stays as it was
                return not_run(row, "as it began")
            stepping = sum(r.stepping_time for p in outcome.phases for r in p.runs.values())
            stepping_cpu = sum(r.stepping_cpu for p in outcome.phases for r in p.runs.values())
            if outcome.complete:
                row["status"], row["error"] = "complete", ""
            else:
                row["status"] = STOPPED if should_stop.ask() else "failed"
                row["error"] = str(outcome.fault)  # the pipeline's one fault record, as metrics.json says it
            row.update(flat(outcome.metrics))
            write_json(folder.path("row.json"), {**row, KEY: snapshot.key()})
            if owner is not None and held(lock_path(Path(owner))) is None:  # the sweep is gone (a second signal)
                raise RuntimeError("the sweep ended before this variant did; nothing of it is kept")
            folder.commit()
    except Exception as error:  # noqa: BLE001 - a variant that could not run to its end: a row, no folder
        row["status"], row["error"] = "error", f"{type(error).__name__}: {error}"
    # kept out of the table (timings differ run to run); sweep.json gathers them. The variant's work: its own
    # time, without the time it waited for its runs' tasks, and theirs; in wall seconds, and in CPU seconds of its
    # thread and its runs' threads (what other processes' work on the machine does not add to)
    waited, run_seconds, run_cpu, tasks = (
        (0.0, 0.0, 0.0, 0) if pool is None else (pool.waited, pool.run_seconds, pool.run_cpu, pool.tasks)
    )
    row[TIMING] = {
        "variant_s": time.perf_counter() - started - waited + run_seconds,
        "stepping_s": stepping,
        "variant_cpu_s": time.thread_time() - cpu_started + run_cpu,
        "stepping_cpu_s": stepping_cpu,
        "run_tasks": tasks,
    }
    return row


def not_run(row: dict[str, Any], when: str) -> dict[str, Any]:
    """The row of a variant the sweep's stop kept from running (``when``: before it began, as it began)."""
    return {**row, "status": NOT_RUN, "error": f"not run: the sweep was stopped {when}"}


def flat(metrics: dict[str, Any], prefix: str = "") -> dict[str, Any]:
    """The numbers of metrics.json as one row: ``proposed.lag_deg``, ``cases.case2.force_reduction``, the safety
    check's verdict and peaks (the fits and the per-run detail stay in the variant's metrics.json)."""
    found: dict[str, Any] = {}
    for key, value in metrics.items():
        if isinstance(value, dict) and key in CONTROLLERS:  # the sections sweep.file.column_problem knows
            found.update(
                {
                    f"{prefix}{key}.{k}": v
                    for k, v in value.items()
                    if isinstance(v, (int, float)) and not isinstance(v, bool)
                }
            )
        elif key == "cases" and isinstance(value, dict) and not prefix:
            for case, pair in value.items():
                found.update(flat(pair, f"cases.{case}."))
        elif key == "safety" and isinstance(value, dict) and not prefix:
            runs = value.get("runs", {}).values()
            found["safety.within_limits"] = bool(value.get("within_limits"))
            if runs:
                found["safety.peak_force"] = max(r["peak_force"] for r in runs)
                found["safety.peak_power"] = max(r["peak_power"] for r in runs)
        elif isinstance(value, (int, float)) and not isinstance(value, bool):
            found[f"{prefix}{key}"] = value
    return found


def prepare_worker(fmus: dict[str, bytes], code: dict[str, Any]) -> str | None:
    """What every variant in a worker shares, done once when the cluster starts rather than in the worker's first
    variant: the pipeline's imports (scipy, for the metrics), the FMUs in this host's store (``fmus``: file name in
    the store → bytes) and their extraction. Nothing for a worker that runs other code than ``code``; its digest."""
    from orchestrator.core.fmi.archive import extract_ahead, keep_extractions
    from orchestrator.pipeline import phases as pipeline  # noqa: F401
    from orchestrator.pipeline.provenance import code_digest, default_store, store_copy

    if code_digest() != code["digest"]:
        return code_digest()
    keep_extractions()
    for name, data in fmus.items():
        try:
            extract_ahead(store_copy(default_store(), name, data))
        except Exception:  # noqa: BLE001 - a head start only: a variant that needs this FMU reports the problem
            pass
    return code_digest()
