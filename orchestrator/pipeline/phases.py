"""The phases of a scenario, run in order, each handing its results on: simulate runs, the network fit, metrics,
figures and the summary. The physics stays in the FMUs and ``components``; this module moves data."""

from __future__ import annotations

import shutil
from pathlib import Path
from typing import Callable

import numpy as np

from orchestrator.core.master import Master, RunFault
from orchestrator.pipeline import provenance
from orchestrator.pipeline.checks import check
from orchestrator.pipeline.fit import fit, fit_failed
from orchestrator.pipeline.metadata import column_units, run_metadata  # noqa: F401 - the pipeline's names too
from orchestrator.pipeline.outcome import Outcome, PhaseOutcome
from orchestrator.pipeline.parallel import ClusterPool, WorkerPool, default_workers, failed_by_itself, run_all
from orchestrator.pipeline.plan import (  # noqa: F401 - the pipeline's names too
    fmu_files,
    fmu_options,
    interface_files,
    planned_networks,
    run_parameters,
    systems,
)
from orchestrator.pipeline.provenance import Local, Snapshot, inputs  # noqa: F401 - the pipeline's names too
from orchestrator.pipeline.scoring import draw, scenario_metrics, with_fault
from orchestrator.process.signals import StopRequested
from orchestrator.report.summary import fit_summary
from orchestrator.scenario import FitPhase, Scenario, SimulatePhase
from orchestrator.scenario.types import run_file_stem
from orchestrator.storage.outputs import OutputFolder, SubFolder
from orchestrator.storage.results import write_json

#: the folder, inside the staging folder, of the runs' traces while the pipeline uses them (removed before commit)
TRACES = ".traces"


def run(
    scenario: Scenario,
    out: Path | OutputFolder | SubFolder,
    progress: Callable[[int], None] | None = None,
    should_stop: Callable[[], str | None] | None = None,
    workers: int | None = None,
    verbose: Callable[[str], None] | None = None,
    figures: bool = True,
    pool: ClusterPool | None = None,
    snapshot: Snapshot | None = None,
) -> Outcome:
    """Run the phases, each as soon as what it needs is there: the runs of every simulate phase that is ready go
    to ``workers`` processes together (default: one per core; case 1's baseline runs beside the training), a fit
    when its data phases are done. Stop at the first fault, keeping what was recorded.

    Everything is checked before anything runs or is written; the results go to a staging folder beside ``out``
    that replaces ``out`` at the end, whole (:class:`orchestrator.storage.outputs.OutputFolder`). ``out`` may also be a
    folder the caller has open (a sweep's variant, an export's training), which the caller commits. ``verbose``
    (``-v``) gets a line per phase as it ends, and the FMUs' log messages go to stderr. ``figures=False`` leaves
    out the PNG figures (a sweep's variants: the sweep draws its own); ``pool``: where the runs go instead of
    ``workers`` processes (a sweep's variant: its cluster).

    What runs is the scenario's :class:`~orchestrator.pipeline.provenance.Snapshot` (``snapshot``, or taken now): every
    file it names read once, run from this host's copies of those bytes; each run's meta.json records the
    digests."""
    workers = default_workers() if workers is None else workers
    if isinstance(out, (OutputFolder, SubFolder)):
        local = (snapshot or provenance.take(scenario)).localized()
        check(scenario, out.target, local=local)
        return _run_into(local, out, progress, should_stop, workers, verbose, figures, pool)
    files_read = inputs(scenario)
    OutputFolder.check(out, files_read)  # the target first: the cheapest check, and the one that guards files
    local = (snapshot or provenance.take(scenario)).localized()
    check(scenario, out, local=local)
    with OutputFolder(out, files_read, about={"command": "run", "scenario": str(scenario.path)}) as folder:
        outcome = _run_into(local, folder, progress, should_stop, workers, verbose, figures, pool)
        if stopped_before_start(outcome, should_stop):
            raise StoppedBeforeStart(str(should_stop()))  # the staging folder goes, the target stays as it was
        folder.commit()
        outcome.run_id = folder.about["run"]
    return outcome


class StoppedBeforeStart(StopRequested):
    """A stop (a signal) came before any run took a step or any fit began: nothing worth keeping was made, and
    the results folder is left as it was rather than replaced by empty runs."""


def stopped_before_start(outcome: Outcome, should_stop: Callable[[], str | None] | None) -> bool:
    """Whether the outcome is only the trace of a stop that came first: asked to stop, and no step taken."""
    if should_stop is None or not should_stop() or outcome.complete:
        return False
    return all(phase.network is None and all(r.steps == 0 for r in phase.runs.values()) for phase in outcome.phases)


def _run_into(
    local: Local,
    folder: OutputFolder | SubFolder,
    progress,
    should_stop,
    workers: int,
    verbose,
    figures: bool,
    pool: ClusterPool | None,
) -> Outcome:
    if pool is not None:
        outcome = _run_phases_in(local, folder, progress, should_stop, pool, verbose, figures)
    else:
        outcome = _run_phases(local, folder, progress, should_stop, workers, verbose, figures)
    for phase in outcome.phases:  # the traces served the metrics and figures; the CSV files are the results
        for result in phase.runs.values():
            result.trace.remove()
    shutil.rmtree(folder.path(TRACES), ignore_errors=True)
    return outcome


def _run_phases(
    local: Local,
    folder: OutputFolder,
    progress: Callable[[int], None] | None,
    should_stop: Callable[[], str | None] | None,
    workers: int,
    verbose: Callable[[str], None] | None,
    figures: bool = True,
) -> Outcome:
    runs = sum(len(p.runs) for p in local.scenario.phases if isinstance(p, SimulatePhase))
    with WorkerPool(workers, runs) as pool:
        return _run_phases_in(local, folder, progress, should_stop, pool, verbose, figures)


def _run_phases_in(
    local: Local,
    folder: OutputFolder,
    progress: Callable[[int], None] | None,
    should_stop: Callable[[], str | None] | None,
    pool: WorkerPool | ClusterPool,
    verbose: Callable[[str], None] | None,
    figures: bool,
) -> Outcome:
    import time

    scenario = local.scenario  # its files the copies of what the snapshot read
    networks = planned_networks(scenario, folder.staging)
    by_phase: dict[str, list] = {}
    started = time.perf_counter()
    # checked already; planned again with the staging folder's paths
    for entry in systems(scenario, local.fmus, networks, echo_log=verbose is not None, interfaces=local.interfaces):
        by_phase.setdefault(entry[0].name, []).append((entry, Master(entry[2])))
    outcomes: dict[str, PhaseOutcome] = {
        p.name: PhaseOutcome(p.name, "fit" if isinstance(p, FitPhase) else "simulate") for p in scenario.phases
    }
    fault: RunFault | None = None
    failures: dict[str, str] = {}
    done: set[str] = set()
    remaining = list(scenario.phases)
    done_steps = 0

    while remaining and fault is None:
        ready = [
            p for p in remaining if isinstance(p, SimulatePhase) and (p.network_from in done or p.network_from is None)
        ]
        if ready:
            batch = [entry for phase in ready for entry in by_phase[phase.name]]
            for (phase, run_name, system), _ in batch:  # each run streams its rows to a file as it goes
                system.trace_path = folder.path(f"{TRACES}/{run_file_stem(phase.name, run_name)}.trace")
            offset = done_steps
            csv_files = [folder.path(f"{run_file_stem(phase.name, run_name)}.csv") for (phase, run_name, _), _ in batch]
            results = run_all(
                [system for (_, _, system), _ in batch],
                [master for _, master in batch],
                pool,
                None if progress is None else (lambda n, o=offset: progress(o + n)),
                should_stop,
                csv_files,
            )
            for ((phase, run_name, system), master), result, csv in zip(batch, results, csv_files):
                done_steps += result.steps
                outcomes[phase.name].runs[run_name] = result
                stem = run_file_stem(phase.name, run_name)
                outcomes[phase.name].files.append(csv)
                outcomes[phase.name].files.append(
                    write_json(
                        folder.path(f"{stem}.meta.json"),
                        run_metadata(local, phase, run_name, system, master, result, folder),
                    )
                )
            # the first run of the batch, in the scenario's order, that failed by itself (else the first stopped):
            # the same whatever the number of workers or the order the runs ended in
            faults = [r.fault for r in results if failed_by_itself(r)] or [r.fault for r in results if not r.complete]
            if faults and fault is None:
                fault = faults[0]
            failures.update(
                {
                    run_file_stem(phase.name, run_name): str(result.fault)
                    for ((phase, run_name, _), _), result in zip(batch, results)
                    if not result.complete
                }
            )
            if verbose is not None:
                for phase in ready:
                    runs = outcomes[phase.name].runs.values()
                    verbose(
                        f"phase {phase.name}: {len(runs)} run(s), {sum(r.steps for r in runs):,} steps, "
                        f"{max((r.wall_time for r in runs), default=0):.1f} s for the longest run, "
                        f"{time.perf_counter() - started:.1f} s since the start"
                    )
            done.update(p.name for p in ready)
            remaining = [p for p in remaining if p not in ready]
            continue
        phase = next(p for p in remaining if isinstance(p, FitPhase) and set(p.data) <= done)
        outcome = outcomes[phase.name]
        fault = _stopped(should_stop, scenario, phase, "before")
        if fault is not None:
            failures[phase.name] = str(fault)
            break
        fit_started = time.perf_counter()
        try:
            outcome.network, outcome.fit = fit(
                phase,
                outcomes,
                folder.path(f"{phase.name}.npz"),
                scenario,
                None if should_stop is None else (lambda: should_stop() is not None),
            )
        except (ValueError, ArithmeticError, np.linalg.LinAlgError, MemoryError) as error:
            fault = fit_failed(scenario, phase, error)  # the runs it read are kept, the results marked incomplete
            failures[phase.name] = str(fault)
            break
        outcome.files += [outcome.network, write_json(folder.path(f"{phase.name}.json"), outcome.fit)]
        fault = _stopped(should_stop, scenario, phase, "during")  # the fit is kept, the results marked incomplete
        if fault is not None:
            failures[phase.name] = str(fault)
        if verbose is not None:
            verbose(
                f"phase {phase.name}: {fit_summary(outcome.fit)}, {outcome.fit['samples']:,} samples, "
                f"{time.perf_counter() - fit_started:.1f} s"
            )
        done.add(phase.name)
        remaining.remove(phase)

    complete = fault is None
    metrics = with_fault(scenario_metrics(scenario, outcomes, complete), fault, failures)
    write_json(folder.path("metrics.json"), metrics)
    figures = draw(scenario, outcomes, folder) if complete and figures else []
    ran = [o for o in outcomes.values() if o.runs or o.fit is not None]
    from orchestrator.report.index_page import page
    from orchestrator.storage.results import atomic_write

    atomic_write(folder.path("index.html"), page(scenario, ran, metrics, figures, fault))
    target = folder.target
    for phase_outcome in ran:  # where the files are once the staging folder is swapped in
        phase_outcome.files = [Path(folder.final(f)) for f in phase_outcome.files]
        phase_outcome.network = Path(folder.final(phase_outcome.network)) if phase_outcome.network else None
    return Outcome(target, complete, ran, metrics, fault, [Path(folder.final(f)) for f in figures], failures)


def _stopped(
    should_stop: Callable[[], str | None] | None, scenario: Scenario, phase: FitPhase, when: str
) -> RunFault | None:
    """The fault of a stop asked for before or during a fit (a signal): the runs do not see it there."""
    reason = should_stop() if should_stop is not None else None
    if not reason:
        return None
    return RunFault(
        None,
        max(scenario.stop_of(p) for p in scenario.phases if p.name in phase.data),
        f"{reason} {when} the fit phase '{phase.name}'",
    )
