"""The kinds of phase the pipeline runs, each an object with one :meth:`PhaseKind.run`, chosen by the phase's class
in :data:`KINDS` (no ``isinstance`` switch in the loop): a simulate phase's runs go to the pool, batched with every
other simulate phase that is ready; a fit reads the runs of its data phases.

A new kind of phase is its dataclass in ``scenario/types.py``, its declaration in ``scenario/declaration.py``
(the ``kind`` a file gives), and a :class:`PhaseKind` here, named in :data:`KINDS`; ``docs/development.md`` has
the worked example."""

from __future__ import annotations

import time
from dataclasses import dataclass, field
from typing import Any, Callable, Protocol

import numpy as np

from orchestrator.core.master import Master, RunFault
from orchestrator.pipeline.fit import fit, fit_failed
from orchestrator.pipeline.local import Local
from orchestrator.pipeline.metadata import run_metadata
from orchestrator.pipeline.outcome import PhaseOutcome
from orchestrator.pipeline.parallel import failed_by_itself, run_all
from orchestrator.report.summary import fit_summary
from orchestrator.scenario.types import FitPhase, Scenario, SimulatePhase, run_file_stem
from orchestrator.storage.results import write_json

#: the folder, inside the staging folder, of the runs' traces while the pipeline uses them (removed before commit)
TRACES = ".traces"


@dataclass
class Running:
    """What the phases of one scenario share while they run: the files they were given and where theirs go, the
    pool, what each phase gave so far, and what the user watches (progress, ``-v``, a stop)."""

    local: Local
    folder: Any  # an OutputFolder or a SubFolder
    pool: Any  # a WorkerPool or a ClusterPool
    by_phase: dict[str, list[tuple[tuple, Master]]]  # phase → its runs: ((phase, run name, system), master)
    outcomes: dict[str, PhaseOutcome]
    progress: Callable[[int], None] | None
    should_stop: Callable[[], str | None] | None
    verbose: Callable[[str], None] | None
    started: float = field(default_factory=time.perf_counter)
    done: set[str] = field(default_factory=set)
    failures: dict[str, str] = field(default_factory=dict)
    done_steps: int = 0

    @property
    def scenario(self) -> Scenario:
        return self.local.scenario


class PhaseKind(Protocol):
    """A kind of phase: when one is ready to run, and how phases of it run."""

    #: the kind's name, as a phase's outcome (and a scenario's ``kind``) says it
    name: str
    #: whether every ready phase of this kind runs in one batch (the runs on the pool together)
    together: bool

    def ready(self, phase: Any, done: set[str]) -> bool:
        """Whether ``phase`` can run once the phases named in ``done`` have."""
        ...

    def run(self, phases: list[Any], running: Running) -> RunFault | None:
        """Run ``phases`` (all ready), recording what they give in ``running``; the first fault, or None."""
        ...


class Simulate:
    """Runs of the system: every ready simulate phase's runs go to the pool together (case 1's baseline beside the
    training), each streaming its rows to its trace and its CSV file as it goes."""

    name, together = "simulate", True

    def ready(self, phase: SimulatePhase, done: set[str]) -> bool:
        return phase.network_from in done or phase.network_from is None

    def run(self, phases: list[SimulatePhase], running: Running) -> RunFault | None:
        folder, outcomes = running.folder, running.outcomes
        batch = [entry for phase in phases for entry in running.by_phase[phase.name]]
        for (phase, run_name, system), _ in batch:
            system.trace_path = folder.path(f"{TRACES}/{run_file_stem(phase.name, run_name)}.trace")
        offset, progress = running.done_steps, running.progress
        csv_files = [folder.path(f"{run_file_stem(phase.name, run_name)}.csv") for (phase, run_name, _), _ in batch]
        results = run_all(
            [system for (_, _, system), _ in batch],
            [master for _, master in batch],
            running.pool,
            None if progress is None else (lambda n, o=offset: progress(o + n)),
            running.should_stop,
            csv_files,
        )
        for ((phase, run_name, system), master), result, csv in zip(batch, results, csv_files):
            running.done_steps += result.steps
            outcomes[phase.name].runs[run_name] = result
            stem = run_file_stem(phase.name, run_name)
            outcomes[phase.name].files.append(csv)
            outcomes[phase.name].files.append(
                write_json(
                    folder.path(f"{stem}.meta.json"),
                    run_metadata(running.local, phase, run_name, system, master, result, folder),
                )
            )
        # the first run of the batch, in the scenario's order, that failed by itself (else the first stopped): the
        # same whatever the number of workers or the order the runs ended in
        faults = [r.fault for r in results if failed_by_itself(r)] or [r.fault for r in results if not r.complete]
        running.failures.update(
            {
                run_file_stem(phase.name, run_name): str(result.fault)
                for ((phase, run_name, _), _), result in zip(batch, results)
                if not result.complete
            }
        )
        if running.verbose is not None:
            for phase in phases:
                runs = outcomes[phase.name].runs.values()
                running.verbose(
                    f"phase {phase.name}: {len(runs)} run(s), {sum(r.steps for r in runs):,} steps, "
                    f"{max((r.wall_time for r in runs), default=0):.1f} s for the longest run, "
                    f"{time.perf_counter() - running.started:.1f} s since the start"
                )
        running.done.update(p.name for p in phases)
        return faults[0] if faults else None


class Fit:
    """The fit of the network (or the limb) from the runs of its data phases, once they are all done."""

    name, together = "fit", False

    def ready(self, phase: FitPhase, done: set[str]) -> bool:
        return set(phase.data) <= done

    def run(self, phases: list[FitPhase], running: Running) -> RunFault | None:
        (phase,) = phases
        scenario, outcome, should_stop = running.scenario, running.outcomes[phase.name], running.should_stop
        fault = _stopped(should_stop, scenario, phase, "before")
        if fault is not None:
            running.failures[phase.name] = str(fault)
            return fault
        fit_started = time.perf_counter()
        try:
            outcome.network, outcome.fit = fit(
                phase,
                running.outcomes,
                running.folder.path(f"{phase.name}.npz"),
                scenario,
                None if should_stop is None else (lambda: should_stop() is not None),
            )
        except (ValueError, ArithmeticError, np.linalg.LinAlgError, MemoryError) as error:
            fault = fit_failed(scenario, phase, error)  # the runs it read are kept, the results marked incomplete
            running.failures[phase.name] = str(fault)
            return fault
        outcome.files += [outcome.network, write_json(running.folder.path(f"{phase.name}.json"), outcome.fit)]
        fault = _stopped(should_stop, scenario, phase, "during")  # the fit is kept, the results marked incomplete
        if fault is not None:
            running.failures[phase.name] = str(fault)
        if running.verbose is not None:
            running.verbose(
                f"phase {phase.name}: {fit_summary(outcome.fit)}, {outcome.fit['samples']:,} samples, "
                f"{time.perf_counter() - fit_started:.1f} s"
            )
        running.done.add(phase.name)
        return fault


#: each phase class and the kind that runs it, in the order the loop offers them the turn
KINDS: dict[type, PhaseKind] = {SimulatePhase: Simulate(), FitPhase: Fit()}


def kind_of(phase: Any) -> PhaseKind:
    """The kind that runs ``phase``."""
    return KINDS[type(phase)]


def next_batch(remaining: list[Any], done: set[str]) -> list[Any]:
    """The phases to run next: of the first kind (in :data:`KINDS`'s order) with a ready phase, every ready one
    where the kind runs them together, else the first."""
    for kind in KINDS.values():
        ready = [p for p in remaining if kind_of(p) is kind and kind.ready(p, done)]
        if ready:
            return ready if kind.together else ready[:1]
    raise RuntimeError(f"no phase of {[p.name for p in remaining]} can run after {sorted(done)}")  # checked before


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
