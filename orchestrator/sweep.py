"""Parameter sweeps and Monte Carlo studies: variants of a base scenario, each run as a task on dask.distributed.

A sweep file names a base scenario, the parameters to vary (a grid, or random samples from stated distributions
with a seed), the metric to plot, and optionally the phases to run. Each variant is the base scenario with the
values set at the parameter's targets (dotted paths, see :func:`orchestrator.scenario.load`). Results go to
``DIR/variants/<id>/`` (the variant's own results and ``row.json``) and ``DIR/sweep.csv``. A variant whose
``row.json`` says it completed with the same values and the same files (:func:`row_keys`) is not run again, so an
interrupted sweep restarted with the same ``--out`` resumes; a failed, stopped or changed variant runs again.
"""

from __future__ import annotations

import csv
import io
import json
import time
from pathlib import Path
from typing import Any

from .errors import InputError, quote
from .names import inside, resolved
from .sweep_file import (CONTROLLERS, Sweep, Swept, blamed, load_sweep, select_phases, variant_id,  # noqa: F401
                         variant_overrides)

#: a row's timing, handed back by the worker and gathered in sweep.json, never written to sweep.csv
TIMING = "_timing"
#: what a row in row.json is valid for (:func:`row_keys`), never written to sweep.csv
KEY = "_key"
#: the status of a variant the sweep's stop ended, and of one it never began
STOPPED, NOT_RUN = "stopped", "not run"


def check(sweep: Sweep) -> list:
    """Every variant must be a valid scenario: found before any task is submitted (the base is read once); the
    variants' scenarios, in order."""
    from .scenario import from_raw, read_raw

    raw, sources = read_raw(sweep.base)
    scenarios = []
    for values in sweep.variants:
        try:
            scenario = from_raw(sweep.base, raw, sources, variant_overrides(sweep, values), sweep.results)
        except InputError as error:
            try:  # the base's own problem, which no value of the sweep changes: said as it is
                from_raw(sweep.base, raw, sources, {}, sweep.results)
            except InputError as own:
                if str(own) == str(error):
                    raise
            raise blamed(sweep, values, error) from None
        scenarios.append(select_phases(scenario, sweep.phases, sweep.path))
    return scenarios


def row_keys(sweep: Sweep, scenarios: list, fmus: list[str]) -> list[str]:
    """What each variant's row is valid for: a hash of its resolved parameter values and phases, and of the
    content of every file it reads (the base scenario and what it extends, the FMUs, the networks, the tables).
    A row is reused only if it completed under the same key: a changed value or file runs the variant again."""
    import hashlib

    from .pipeline import fmu_files, inputs

    contents: dict[Path, str] = {}

    def content(path: Path) -> str:
        if path not in contents:
            try:
                with open(path, "rb") as stream:
                    contents[path] = hashlib.file_digest(stream, "sha256").hexdigest()
            except OSError:
                contents[path] = "missing"
        return contents[path]

    keys = []
    for values, scenario in zip(sweep.variants, scenarios):
        built = {resolved(f) for f in fmu_files(scenario, build=False).values()}  # a variant may swap a component
        files = sorted(set(inputs(scenario)) | {resolved(f) for f in fmus} | built)
        text = json.dumps({"values": variant_overrides(sweep, values), "phases": list(sweep.phases or ()),
                           "files": {str(f): content(f) for f in files}}, sort_keys=True, default=repr)  # fmt: skip
        keys.append(hashlib.sha256(text.encode()).hexdigest())
    return keys


def run_variant(base: str, overrides: dict[str, Any], phases: list[str] | None, out: str, values: dict[str, Any],
                index: int, results: str = "results", key: str = "", owner: str | None = None,
                stop: str | None = None) -> dict[str, Any]:  # fmt: skip
    """One task: the variant's pipeline, in this worker process, with the FMUs extracted once per worker; its runs
    are tasks of their own when the cluster has more than one worker on this host (:class:`ClusterPool`).

    Its results and ``row.json`` (with ``key``, what the row is valid for) go to ``out`` through a staging folder
    of its own, inside the sweep's folder ``owner``, whose lock the sweep holds. ``stop``: the name of the
    sweep's stop event; a variant that finds it set when it begins does not run (status 'not run')."""
    from . import pipeline
    from .locks import quiet_notes
    from .fmu_archive import keep_extractions
    from .outputs import OutputFolder
    from .parallel import ClusterPool, ClusterStop
    from .results import write_json
    from .scenario import load

    keep_extractions()
    if owner is not None:  # a variant of a sweep, which has said once what its folder's locks are
        quiet_notes()
    started, cpu_started = time.perf_counter(), time.thread_time()
    row: dict[str, Any] = {"variant": variant_id(index), **values}
    stepping = stepping_cpu = 0.0
    pool = None
    should_stop = ClusterStop(stop)
    if should_stop.ask() is not None:
        return _not_run(row, "before it began")
    try:
        pool = ClusterPool(stop)
        scenario = select_phases(load(base, overrides, Path(results)), phases)
        about = {"command": "sweep", "variant": variant_id(index)}
        with OutputFolder(Path(out), pipeline.inputs(scenario), owner=owner and Path(owner), about=about) as folder:
            try:
                outcome = pipeline.run(scenario, folder, should_stop=should_stop, figures=False, pool=pool)
                if pipeline.stopped_before_start(outcome, should_stop):  # its folder stays as it was
                    return _not_run(row, "as it began")
                stepping = sum(r.stepping_time for p in outcome.phases for r in p.runs.values())
                stepping_cpu = sum(r.stepping_cpu for p in outcome.phases for r in p.runs.values())
                if outcome.complete:
                    row["status"], row["error"] = "complete", ""
                else:
                    row["status"] = STOPPED if should_stop.ask() else "failed"
                    row["error"] = str(outcome.fault)
                row.update(_flat(outcome.metrics))
            except Exception as error:  # noqa: BLE001 - a broken variant is a row of the table, not the end
                row["status"], row["error"] = "error", f"{type(error).__name__}: {error}"
            write_json(folder.path("row.json"), {**row, KEY: key})
            folder.commit()
    except Exception as error:  # noqa: BLE001 - the variant's folder could not be used: a row, not kept
        row["status"], row["error"] = "error", f"{type(error).__name__}: {error}"
    # kept out of the table (timings differ run to run); sweep.json gathers them. The variant's work: its own
    # time, without the time it waited for its runs' tasks, and theirs; in wall seconds, and in CPU seconds of its
    # thread and its runs' threads (what other processes' work on the machine does not add to)
    waited, run_seconds, run_cpu, tasks = (0.0, 0.0, 0.0, 0) if pool is None else (
        pool.waited, pool.run_seconds, pool.run_cpu, pool.tasks)  # fmt: skip
    row[TIMING] = {"variant_s": time.perf_counter() - started - waited + run_seconds, "stepping_s": stepping,
                   "variant_cpu_s": time.thread_time() - cpu_started + run_cpu, "stepping_cpu_s": stepping_cpu,
                   "run_tasks": tasks}  # fmt: skip
    return row


def _not_run(row: dict[str, Any], when: str) -> dict[str, Any]:
    """The row of a variant the sweep's stop kept from running (``when``: before it began, as it began)."""
    return {**row, "status": NOT_RUN, "error": f"not run: the sweep was stopped {when}"}


def _flat(metrics: dict[str, Any], prefix: str = "") -> dict[str, Any]:
    """The numbers of metrics.json as one row: ``proposed.lag_deg``, ``cases.case2.force_reduction``, the safety
    check's verdict and peaks (the fits and the per-run detail stay in the variant's metrics.json)."""
    flat: dict[str, Any] = {}
    for key, value in metrics.items():
        if isinstance(value, dict) and key in CONTROLLERS:  # the sections sweep_file.column_problem knows
            flat.update({f"{prefix}{key}.{k}": v for k, v in value.items()
                         if isinstance(v, (int, float)) and not isinstance(v, bool)})  # fmt: skip
        elif key == "cases" and isinstance(value, dict) and not prefix:
            for case, pair in value.items():
                flat.update(_flat(pair, f"cases.{case}."))
        elif key == "safety" and isinstance(value, dict) and not prefix:
            runs = value.get("runs", {}).values()
            flat["safety.within_limits"] = bool(value.get("within_limits"))
            if runs:
                flat["safety.peak_force"] = max(r["peak_force"] for r in runs)
                flat["safety.peak_power"] = max(r["peak_power"] for r in runs)
        elif isinstance(value, (int, float)) and not isinstance(value, bool):
            flat[f"{prefix}{key}"] = value
    return flat


def run(sweep: Sweep, out: Path, scheduler: str | None = None, workers: int | None = None,
        progress: bool = True, verbose=None, should_stop=None) -> list[dict[str, Any]]:  # fmt: skip
    """Run every variant not yet done on a dask.distributed cluster; write sweep.csv and the plots.

    ``should_stop`` (a signal's reason, asked while the variants run): the variants running stop after their
    current step and keep their results, marked stopped; those not begun are not run; the table is written."""
    from . import pipeline
    from .outputs import SweepFolder

    out = Path(out)
    if scheduler is not None:
        _check_scheduler(scheduler)
    scenarios = check(sweep)
    # built once, here, before any worker needs them: every FMU a variant runs
    fmus = sorted({str(p) for scenario in distinct_fmus(scenarios) for p in pipeline.fmu_files(scenario).values()})
    keys = row_keys(sweep, scenarios, fmus)
    inputs = sorted({sweep.path, *(f for scenario in scenarios for f in pipeline.inputs(scenario))})
    with SweepFolder(out, inputs):  # the sweep writes in place (it resumes), each variant through its own staging folder
        return _run(sweep, resolved(out), scheduler, workers, progress, verbose, fmus, keys, should_stop)


def distinct_fmus(scenarios: list) -> list:
    """One variant per distinct choice of FMUs (a variant may swap a component, or its FMI version)."""
    distinct = {repr(sorted((i, r.component, r.fmi, str(r.path)) for i, r in s.fmus.items())): s for s in scenarios}
    return list(distinct.values())


def _check_scheduler(address: str) -> None:
    """A scheduler's address, as dask reads it (scheme://host:port, tcp by default), refused before anything is
    made; whether one answers there is known only by connecting."""
    from distributed.comm.addressing import parse_address, parse_host_port
    from distributed.comm.registry import backends

    try:
        scheme, location = parse_address(address)
        if scheme not in backends:
            raise ValueError(f"unknown scheme '{scheme}' (known: {', '.join(sorted(backends))})")
        if scheme in ("tcp", "tls", "ws", "wss"):
            parse_host_port(location)
    except ValueError as error:
        raise InputError(f"--scheduler: {quote(address)} is not a scheduler's address ({error}); e.g. "
                         "tcp://HOST:8786") from None  # fmt: skip


def prepare_worker(fmus: list[str]) -> None:
    """What every variant in a worker shares, done once when the cluster starts rather than in the worker's first
    variant: the pipeline's imports (scipy, for the metrics) and the extraction of each FMU."""
    from . import pipeline  # noqa: F401
    from .fmu_archive import extract_ahead, keep_extractions

    keep_extractions()
    for path in fmus:
        try:
            extract_ahead(Path(path))
        except Exception:  # noqa: BLE001 - a head start only: a variant that needs this FMU reports the problem
            pass


def reusable(row: Any, index: int, key: str) -> bool:
    """Whether a variant's row.json may stand for it: its own, complete, and made with the same key."""
    return (isinstance(row, dict) and row.get("variant") == variant_id(index) and row.get("status") == "complete"
            and row.get(KEY) == key)  # fmt: skip


def _run(sweep: Sweep, out: Path, scheduler: str | None, workers: int | None, progress: bool,
         verbose, fmus: list[str], keys: list[str], should_stop=None) -> list[dict[str, Any]]:  # fmt: skip
    import uuid

    from dask.distributed import Client, Event, LocalCluster
    from dask.distributed import wait as wait_for

    from . import manifest
    from .parallel import default_workers
    from .progress import Progress
    from .results import atomic_write
    from .signals import blocked

    previous = manifest.read(out) if out.is_dir() else None
    about = {"sweep": sweep.name, "file": str(sweep.path)}

    def claim() -> None:
        """Make the folder a sweep's (its marker), once the cluster is there: a sweep that cannot reach one makes
        nothing."""
        out.mkdir(parents=True, exist_ok=True)
        if previous is None or previous.legacy:
            manifest.write_sweep(out, about, [])
            if previous is not None and previous.kind == "sweep":  # an older version's marker, under the run's name
                (out / manifest.RUN_MARKER).unlink(missing_ok=True)

    rows: dict[int, dict[str, Any]] = {}
    todo = []
    for index, values in enumerate(sweep.variants):
        done = out / "variants" / variant_id(index) / "row.json"
        try:
            row = json.loads(done.read_text()) if done.is_file() else None
        except (OSError, ValueError):
            row = None  # unreadable: run the variant again
        if reusable(row, index, keys[index]) and manifest.complete(done.parent):  # and its folder whole
            row.pop(KEY)
            rows[index] = row
        else:
            todo.append(index)
    timing: dict[str, Any] = {"variants_run": len(todo), "variants_skipped": len(rows)}
    if todo and not (should_stop and should_stop()):
        cluster = None
        with blocked():  # the cluster's processes start with SIGINT and SIGTERM blocked: the sweep stops them
            if scheduler is None:
                import dask

                # a worker is sent a task only when it has a thread free (dask's default, 1.1, sends a one-thread
                # worker two): the runs of a variant then go to the worker that is free, not behind another run.
                # And no statistical profiler in the workers: it samples the running task's stack every 10 ms for
                # the dashboard, which this cluster does not have, and made a step loop a fifth slower (87-95
                # against 70-72 µs a step, measured alternating)
                with dask.config.set({"distributed.scheduler.worker-saturation": 1.0,
                                      "distributed.worker.profile.enabled": False}):  # fmt: skip
                    cluster = LocalCluster(n_workers=workers or default_workers(), threads_per_worker=1,
                                           processes=True, dashboard_address=None, host="127.0.0.1")  # fmt: skip
            client = Client(cluster if cluster is not None else scheduler)
        stop_name = f"phri-cosim-sweep-stop-{uuid.uuid4().hex}"
        stop_event = Event(stop_name, client=client)
        try:
            client.wait_for_workers(1)  # an existing cluster's workers may still be joining; none runs without one
            claim()
            timing["workers"] = len(client.scheduler_info()["workers"])
            started = time.perf_counter()  # the workers' preparation is part of the sweep's time, not a variant's
            client.run(prepare_worker, fmus)  # the workers there now; one that joins later prepares in its first task
            timing["worker_setup_s"] = time.perf_counter() - started
            futures = {client.submit(run_variant, str(sweep.base), variant_overrides(sweep, sweep.variants[i]),
                                     list(sweep.phases) if sweep.phases else None,
                                     str(out / "variants" / variant_id(i)), sweep.variants[i], i,
                                     str(resolved(sweep.results)), keys[i], str(out), stop_name,
                                     key=f"{sweep.name}-{variant_id(i)}-{uuid.uuid4().hex[:8]}",
                                     pure=False): i for i in todo}  # fmt: skip
            bar = Progress(len(sweep.variants), sweep.name, not progress, unit="variant")
            bar(len(rows))
            pending, stop_sent = set(futures), False
            while pending:
                if not stop_sent and should_stop is not None and should_stop():
                    stop_event.set()  # the running variants stop after their step, the others do not begin
                    stop_sent = True
                try:
                    finished, pending = wait_for(pending, timeout=0.25, return_when="FIRST_COMPLETED")
                except TimeoutError:
                    continue
                for future in finished:
                    index = futures[future]
                    try:
                        row = future.result()
                    except Exception as error:  # noqa: BLE001 - a worker lost: the variant's row says so
                        row = {"variant": variant_id(index), **sweep.variants[index], "status": "error",
                               "error": f"{type(error).__name__}: {error}"}  # fmt: skip
                    rows[index] = row
                    bar(len(rows))
                    if verbose is not None:
                        verbose(f"{row['variant']}: {row['status']} {row.get('error', '')}".strip())
            bar.close()
            timing["seconds"] = time.perf_counter() - started
            timing["variants_per_second"] = len(todo) / timing["seconds"]
            runs = [rows[i].pop(TIMING) for i in todo if TIMING in rows.get(i, {})]
            if runs:  # what a variant costs beyond stepping its simulations
                overheads = [r["variant_s"] - r["stepping_s"] for r in runs]
                timing["variant_s"] = {"mean": sum(r["variant_s"] for r in runs) / len(runs),
                                       "max": max(r["variant_s"] for r in runs)}  # fmt: skip
                timing["stepping_s"] = {"mean": sum(r["stepping_s"] for r in runs) / len(runs)}
                timing["overhead_s"] = {"mean": sum(overheads) / len(overheads), "max": max(overheads)}
                cpu_overheads = [r["variant_cpu_s"] - r["stepping_cpu_s"] for r in runs]
                timing["overhead_cpu_s"] = {"mean": sum(cpu_overheads) / len(runs), "max": max(cpu_overheads)}
                timing["run_tasks"] = sum(r["run_tasks"] for r in runs)  # runs handed to the cluster as tasks
        finally:
            try:
                stop_event.clear()
            except Exception:  # noqa: BLE001, S110 - a scheduler already gone keeps nothing to clear
                pass
            client.close()
            if cluster is not None:
                cluster.close()
    claim()  # (again, for a sweep with nothing to run)
    for index in range(len(sweep.variants)):  # a variant the stop kept from being submitted: a row that says so
        if index not in rows:
            rows[index] = _not_run({"variant": variant_id(index), **sweep.variants[index]}, "before it began")
    timing["variants_run"] = sum(1 for i in todo if rows[i]["status"] != NOT_RUN)
    ordered = [rows[i] for i in sorted(rows)]
    written = [write_table(inside(out, "sweep.csv"), sweep, ordered),
               atomic_write(inside(out, "sweep.json"), json.dumps({"sweep": str(sweep.path), **timing}, indent=2) + "\n")]
    written += plot(out, sweep, ordered)
    names = {path.name for path in written}
    for name in (previous.entries if previous is not None else {}):  # what an earlier sweep here drew and this one did not
        if name not in names and "/" not in name and name.endswith((".png", ".csv", ".json")):
            (out / name).unlink(missing_ok=True)
    manifest.write_sweep(out, about, sorted(names))
    return ordered


def write_table(path: Path, sweep: Sweep, rows: list[dict[str, Any]]) -> Path:
    from .results import atomic_write

    fixed = ["variant", *[p.name for p in sweep.parameters], "status", "error"]
    metrics = sorted({k for row in rows for k in row if not k.startswith("_")} - set(fixed))
    buffer = io.StringIO()
    writer = csv.DictWriter(buffer, fieldnames=fixed + metrics, lineterminator="\n")
    writer.writeheader()
    for row in rows:
        writer.writerow({k: (repr(v) if isinstance(v, float) else v) for k, v in row.items() if not k.startswith("_")})
    return atomic_write(path, buffer.getvalue())


def plot(out: Path, sweep: Sweep, rows: list[dict[str, Any]]) -> list[Path]:
    """For each swept parameter: the rms force of both controllers and the chosen metric against it."""
    from . import plots
    from .metrics import column_unit

    drawn = []
    if sweep.section != "grid" and len(sweep.parameters) >= 2:  # a Monte Carlo population: one figure, over the first two
        done = [r for r in rows if r.get("status") == "complete"]
        names = [p.name for p in sweep.parameters]
        return [plots.population(inside(out, figure_name(sweep, names[0])), sweep.name, done, names, sweep.metric)
                ] if done else []  # fmt: skip
    for parameter in sweep.parameters:
        done = [r for r in rows if r.get("status") == "complete" and isinstance(r.get(parameter.name), (int, float))]
        if not done:
            continue
        unit, others = column_unit(sweep.metric) or "", [p.name for p in sweep.parameters if p.name != parameter.name]
        drawn.append(plots.sweep(inside(out, figure_name(sweep, parameter.name)), f"{sweep.name}: {sweep.metric}",
                                 parameter.name, done, sweep.metric, unit, others))  # fmt: skip
    return drawn


def figure_name(sweep: Sweep, parameter: str) -> str:
    """The file of the figure against ``parameter`` in the sweep's folder."""
    return f"{sweep.name}_{parameter}.png"
