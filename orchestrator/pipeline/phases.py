"""The phases of a scenario, run in order, each handing its results on: simulate runs, the network fit, metrics,
figures and the summary. The physics stays in the FMUs and ``components``; this module moves data."""

from __future__ import annotations

import shutil
from pathlib import Path
from typing import Callable

from orchestrator.core.master import Master, RunFault
from orchestrator.pipeline import provenance
from orchestrator.pipeline.checks import check
from orchestrator.pipeline.cluster_pool import ClusterPool
from orchestrator.pipeline.metadata import column_units, run_metadata  # noqa: F401 - the pipeline's names too
from orchestrator.pipeline.outcome import Outcome, PhaseOutcome
from orchestrator.pipeline.parallel import RunPool, WorkerPool, default_workers
from orchestrator.pipeline.phase_kinds import TRACES, Running, kind_of, next_batch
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
from orchestrator.scenario.types import Scenario, SimulatePhase
from orchestrator.storage.outputs import OutputFolder, SubFolder
from orchestrator.storage.results import write_json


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
    pool: RunPool,
    verbose: Callable[[str], None] | None,
    figures: bool,
) -> Outcome:
    scenario = local.scenario  # its files the copies of what the snapshot read
    networks = planned_networks(scenario, folder.staging)
    by_phase: dict[str, list] = {}
    # checked already; planned again with the staging folder's paths
    for entry in systems(scenario, local.fmus, networks, echo_log=verbose is not None, interfaces=local.interfaces):
        by_phase.setdefault(entry[0].name, []).append((entry, Master(entry[2])))
    outcomes = {p.name: PhaseOutcome(p.name, kind_of(p).name) for p in scenario.phases}
    running = Running(local, folder, pool, by_phase, outcomes, progress, should_stop, verbose)
    fault: RunFault | None = None
    remaining = list(scenario.phases)
    while remaining and fault is None:  # each kind of phase runs its own (orchestrator.pipeline.phase_kinds)
        batch = next_batch(remaining, running.done)
        fault = kind_of(batch[0]).run(batch, running)
        remaining = [p for p in remaining if p.name not in running.done]
    failures = running.failures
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
