"""The phases of a scenario, run in order, each handing its results on: simulate runs, the network fit, metrics,
figures and the summary. The physics stays in the FMUs and ``components``; this module moves data."""

from __future__ import annotations

import copy
import shutil
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Callable

import numpy as np

from components import limb_identification, rbf_training
from components.limb_model import load_estimator_model
from components.rbf import NetworkFileError
from orchestrator.core import limits
from orchestrator.core.master import Master, RunFault, RunResult, SetupError, System
from orchestrator.errors import InputError
from orchestrator.pipeline import provenance
from orchestrator.pipeline.parallel import ClusterPool, WorkerPool, default_workers, failed_by_itself, run_all
from orchestrator.pipeline.provenance import Local, Snapshot, fmu_files, inputs, interface_files  # noqa: F401 - the pipeline's names too
from orchestrator.process.signals import StopRequested
from orchestrator.report import metrics as metric_functions
from orchestrator.report.summary import fit_summary
from orchestrator.scenario import FIGURES, FitPhase, Scenario, Signal, SimulatePhase
from orchestrator.scenario.types import run_file_stem
from orchestrator.storage.names import resolved
from orchestrator.storage.outputs import OutputFolder, SubFolder
from orchestrator.storage.results import column_types, versions, write_json


@dataclass
class PhaseOutcome:
    name: str
    kind: str
    runs: dict[str, RunResult] = field(default_factory=dict)
    files: list[Path] = field(default_factory=list)
    network: Path | None = None
    fit: dict[str, Any] | None = None


@dataclass
class Outcome:
    """What a scenario run produced."""

    out: Path
    complete: bool
    phases: list[PhaseOutcome]
    metrics: dict[str, Any]
    fault: RunFault | None = None  # the first cause; metrics.json's ``fault`` is its text, which every reader shows
    figures: list[Path] = field(default_factory=list)
    failures: dict[str, str] = field(default_factory=dict)  # every run that did not complete (its file stem) → why
    run_id: str | None = None  # the results folder's marker's id of this run


def run_parameters(scenario: Scenario, phase: SimulatePhase, overrides: dict, network: tuple[str, Path, tuple] | None
                   ) -> dict[str, dict[str, Any]]:  # fmt: skip
    """The parameters of one run: the instances', then the phase's, then the run's, then the network it loads."""
    merged: dict[str, dict[str, Any]] = {name: dict(ref.parameters) for name, ref in scenario.fmus.items()}
    for layer in (phase.parameters, overrides):
        for instance, values in layer.items():
            merged.setdefault(instance, {}).update(values)
    if network is not None:
        instance, path, inputs = network
        merged.setdefault(instance, {}).update({"network_file": str(path), "inputs": ",".join(inputs)})
    return merged


def systems(scenario: Scenario, files: dict[str, Path], networks: dict[str, tuple[Path, tuple]],
            echo_log: bool = False, interfaces: dict[str, Path] | None = None
            ) -> list[tuple[SimulatePhase, str, System]]:  # fmt: skip
    """Every simulation the scenario will run, as a :class:`System` (networks by the path their fit will write;
    ``interfaces``: the FMU each instance must match, else :func:`interface_files`)."""
    interfaces = interface_files(scenario) if interfaces is None else interfaces
    planned = []
    for phase in scenario.phases:
        if not isinstance(phase, SimulatePhase):
            continue
        network = None
        if phase.network_from is not None:
            path, inputs = networks[phase.network_from]
            network = (phase.network_instance, path, inputs)
        elif phase.network_file is not None:
            inputs = load_estimator_model(phase.network_file).input_names
            network = (phase.network_instance, phase.network_file, inputs)
        for run in phase.runs:
            system = System(
                fmus=files, connections=scenario.connections,
                parameters=run_parameters(scenario, phase, run.parameters, network),
                step=scenario.step, start=scenario.start, stop=phase.stop or scenario.stop,
                algorithm=scenario.algorithm, order=scenario.order, record=scenario.record,
                record_every=scenario.record_every, interfaces=interfaces, echo_log=echo_log,
                algebraic_loops=scenario.algebraic_loops, realtime=scenario.realtime,
                events=scenario.events if phase.events is None else phase.events,
                **fmu_options(scenario),
            )  # fmt: skip
            planned.append((phase, run.name, system))
    return planned


def fmu_options(scenario: Scenario) -> dict[str, Any]:
    """The System fields the scenario's fmus section and limits give: each FMU's interface and integrator, and
    the limits on FMU archives."""
    return {"run_as": {name: ref.run_as for name, ref in scenario.fmus.items() if ref.run_as is not None},
            "integration": {name: ref.integration for name, ref in scenario.fmus.items()
                            if ref.integration is not None},
            "max_fmu_bytes": scenario.limits.max_fmu_bytes, "max_fmu_entries": scenario.limits.max_fmu_entries,
            "max_steps": scenario.limits.max_steps}


def planned_networks(scenario: Scenario, out: Path) -> dict[str, tuple[Path, tuple]]:
    return {p.name: (resolved(Path(out) / f"{p.name}.npz"), p.estimator_inputs) for p in scenario.phases
            if isinstance(p, FitPhase)}  # fmt: skip


def check(scenario: Scenario, out: Path, build: bool = True, local: Local | None = None
          ) -> list[tuple[tuple[SimulatePhase, str, System], Master]]:  # fmt: skip
    """Every simulation the scenario will run, with its master built (all checks, nothing run, nothing written);
    every problem found. ``local``: the scenario's snapshot as it runs here (its FMUs, its files' copies), checked
    in its stead, with the user's paths in what is said."""
    if local is not None:
        try:
            return _check(local.scenario, out, local.fmus, local.interfaces)
        except InputError as error:
            raise local.user_error(error) from None
    return _check(scenario, out, fmu_files(scenario, build), None)


def _check(scenario: Scenario, out: Path, files: dict[str, Path], interfaces: dict[str, Path] | None
           ) -> list[tuple[tuple[SimulatePhase, str, System], Master]]:  # fmt: skip
    checked, problems = [], []
    networks = planned_networks(scenario, out)
    planned = {path for path, _ in networks.values()}
    for entry in systems(scenario, files, networks, interfaces=interfaces):
        system = entry[2]
        try:
            checked.append((entry, Master(system)))
            _check_network_files(system, planned)
            _check_trajectory_files(system)
        except SetupError as error:
            problems += error.problems
    if checked and scenario.metrics is not None:
        problems += _metrics_problems(scenario.metrics, checked[0][1])
    if problems:  # the same wiring fault in every run is said once
        raise SetupError([p if p.startswith(str(scenario.path)) else f"{scenario.path}: {p}"
                          for p in dict.fromkeys(problems)])  # fmt: skip
    return checked


def _metrics_problems(metrics: Any, master: Master) -> list[str]:
    """The metrics read Real signals: a force, a position, an intention of another FMI type is refused."""
    problems = []
    for key in ("force", "position", "velocity", "intention", "estimate", "outside"):
        signal = getattr(metrics, key)
        slave = master.instances.get(signal.instance) if signal is not None else None
        port = slave.ports.get(signal.variable) if slave is not None else None
        if port is not None and port.type != "Real":
            problems.append(f"metrics.{key}: {signal} is {port.type}; the metrics read Real signals")
    return problems


def _check_network_files(system: System, planned: set[Path]) -> None:
    """A network file given as a parameter must exist, load, and be trained for the inputs it is given."""
    for instance, values in system.parameters.items():
        network = values.get("network_file")
        if not isinstance(network, str) or not network or resolved(network) in planned:
            continue
        inputs = values.get("inputs")
        expect = tuple(i.strip() for i in inputs.split(",")) if isinstance(inputs, str) else None
        where = f"parameters of '{instance}': network_file"
        _check_size(Path(network), where)
        try:
            model = load_estimator_model(network)
            if expect is not None and model.input_names != expect:
                raise NetworkFileError(f"{network}: network trained for inputs {list(model.input_names)}, but the "
                                       f"estimator is configured for {list(expect)}")  # fmt: skip
        except NetworkFileError as error:
            raise SetupError([f"{where}: {error}"]) from None


def _check_trajectory_files(system: System) -> None:
    """A human that reads its intention from a table ('trajectory: table') must find a readable table.

    A relative path is taken from the working directory, as the human FMU takes it (after its own resources)."""
    from components.human import TableTrajectory

    for instance, values in system.parameters.items():
        if values.get("trajectory") != "table":
            continue
        where = f"parameters of '{instance}': trajectory_file"
        table = values.get("trajectory_file")
        if not isinstance(table, str) or not table:
            raise SetupError([f"{where}: missing: trajectory 'table' reads its intention from a CSV file"])
        path = Path(table)
        if not path.is_absolute() and not path.exists():
            raise SetupError([f"{where}: {table} not found (a relative path is taken from the working directory "
                              f"{Path.cwd()})"])  # fmt: skip
        _check_size(path, where)
        try:
            TableTrajectory.from_csv(path)
        except ValueError as error:
            raise SetupError([f"{where}: {error}"]) from None


def _check_size(path: Path, where: str) -> None:
    try:
        if path.is_dir():
            raise SetupError([f"{where}: {path} is a folder, not a file"])
        size = path.stat().st_size if path.exists() else 0
    except OSError as error:
        raise SetupError([f"{where}: {path}: cannot read it ({error.strerror or error})"]) from None
    if size > limits.MAX_DATA_BYTES:
        raise SetupError([f"{where}: {path} is {size / 2**20:.0f} MiB, more than the {limits.MAX_DATA_BYTES >> 20} MiB "
                          "a data file may have"])  # fmt: skip


#: the folder, inside the staging folder, of the runs' traces while the pipeline uses them (removed before commit)
TRACES = ".traces"


def run(scenario: Scenario, out: Path | OutputFolder | SubFolder, progress: Callable[[int], None] | None = None,
        should_stop: Callable[[], str | None] | None = None, workers: int | None = None,
        verbose: Callable[[str], None] | None = None, figures: bool = True, pool: ClusterPool | None = None,
        snapshot: Snapshot | None = None) -> Outcome:  # fmt: skip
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


def _run_into(local: Local, folder: OutputFolder | SubFolder, progress, should_stop, workers: int,
              verbose, figures: bool, pool: ClusterPool | None) -> Outcome:  # fmt: skip
    if pool is not None:
        outcome = _run_phases_in(local, folder, progress, should_stop, pool, verbose, figures)
    else:
        outcome = _run_phases(local, folder, progress, should_stop, workers, verbose, figures)
    for phase in outcome.phases:  # the traces served the metrics and figures; the CSV files are the results
        for result in phase.runs.values():
            result.trace.remove()
    shutil.rmtree(folder.path(TRACES), ignore_errors=True)
    return outcome


def _run_phases(local: Local, folder: OutputFolder, progress: Callable[[int], None] | None,
                should_stop: Callable[[], str | None] | None, workers: int,
                verbose: Callable[[str], None] | None, figures: bool = True) -> Outcome:  # fmt: skip
    runs = sum(len(p.runs) for p in local.scenario.phases if isinstance(p, SimulatePhase))
    with WorkerPool(workers, runs) as pool:
        return _run_phases_in(local, folder, progress, should_stop, pool, verbose, figures)


def _run_phases_in(local: Local, folder: OutputFolder, progress: Callable[[int], None] | None,
                   should_stop: Callable[[], str | None] | None, pool: WorkerPool | ClusterPool,
                   verbose: Callable[[str], None] | None, figures: bool) -> Outcome:  # fmt: skip
    import time

    scenario = local.scenario  # its files the copies of what the snapshot read
    networks = planned_networks(scenario, folder.staging)
    by_phase: dict[str, list] = {}
    started = time.perf_counter()
    # checked already; planned again with the staging folder's paths
    for entry in systems(scenario, local.fmus, networks, echo_log=verbose is not None, interfaces=local.interfaces):
        by_phase.setdefault(entry[0].name, []).append((entry, Master(entry[2])))
    outcomes: dict[str, PhaseOutcome] = {
        p.name: PhaseOutcome(p.name, "fit" if isinstance(p, FitPhase) else "simulate") for p in scenario.phases}
    fault: RunFault | None = None
    failures: dict[str, str] = {}
    done: set[str] = set()
    remaining = list(scenario.phases)
    done_steps = 0

    while remaining and fault is None:
        ready = [p for p in remaining if isinstance(p, SimulatePhase) and (p.network_from in done or p.network_from is None)]
        if ready:
            batch = [entry for phase in ready for entry in by_phase[phase.name]]
            for (phase, run_name, system), _ in batch:  # each run streams its rows to a file as it goes
                system.trace_path = folder.path(f"{TRACES}/{run_file_stem(phase.name, run_name)}.trace")
            offset = done_steps
            csv_files = [folder.path(f"{run_file_stem(phase.name, run_name)}.csv") for (phase, run_name, _), _ in batch]
            results = run_all([system for (_, _, system), _ in batch], [master for _, master in batch], pool,
                              None if progress is None else (lambda n, o=offset: progress(o + n)), should_stop,
                              csv_files)  # fmt: skip
            for ((phase, run_name, system), master), result, csv in zip(batch, results, csv_files):
                done_steps += result.steps
                outcomes[phase.name].runs[run_name] = result
                stem = run_file_stem(phase.name, run_name)
                outcomes[phase.name].files.append(csv)
                outcomes[phase.name].files.append(write_json(folder.path(f"{stem}.meta.json"), _metadata(
                    local, phase, run_name, system, master, result, folder)))  # fmt: skip
            # the first run of the batch, in the scenario's order, that failed by itself (else the first stopped):
            # the same whatever the number of workers or the order the runs ended in
            faults = [r.fault for r in results if failed_by_itself(r)] or [r.fault for r in results if not r.complete]
            if faults and fault is None:
                fault = faults[0]
            failures.update({run_file_stem(phase.name, run_name): str(result.fault) for ((phase, run_name, _), _), result
                             in zip(batch, results) if not result.complete})  # fmt: skip
            if verbose is not None:
                for phase in ready:
                    runs = outcomes[phase.name].runs.values()
                    verbose(f"phase {phase.name}: {len(runs)} run(s), {sum(r.steps for r in runs):,} steps, "
                            f"{max((r.wall_time for r in runs), default=0):.1f} s for the longest run, "
                            f"{time.perf_counter() - started:.1f} s since the start")  # fmt: skip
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
            outcome.network, outcome.fit = fit(phase, outcomes, folder.path(f"{phase.name}.npz"), scenario,
                                               None if should_stop is None else (lambda: should_stop() is not None))
        except (ValueError, ArithmeticError, np.linalg.LinAlgError, MemoryError) as error:
            fault = _fit_failed(scenario, phase, error)  # the runs it read are kept, the results marked incomplete
            failures[phase.name] = str(fault)
            break
        outcome.files += [outcome.network, write_json(folder.path(f"{phase.name}.json"), outcome.fit)]
        fault = _stopped(should_stop, scenario, phase, "during")  # the fit is kept, the results marked incomplete
        if fault is not None:
            failures[phase.name] = str(fault)
        if verbose is not None:
            verbose(f"phase {phase.name}: {fit_summary(outcome.fit)}, {outcome.fit['samples']:,} samples, "
                    f"{time.perf_counter() - fit_started:.1f} s")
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


def with_fault(metrics: dict[str, Any], fault: RunFault | None, failures: dict[str, str]) -> dict[str, Any]:
    """metrics.json with the one record of what ended an incomplete pipeline, after ``complete``: ``fault``, the
    first cause's text (what the command line, index.html, the API and a sweep's table all show), and
    ``failures``, every run or fit that did not complete and why. A complete run's file is as before."""
    if fault is None:
        return metrics
    ordered = {}
    for key, value in metrics.items():
        ordered[key] = value
        if key == "complete":
            ordered["fault"], ordered["failures"] = str(fault), dict(failures)
    return ordered


def _stopped(should_stop: Callable[[], str | None] | None, scenario: Scenario, phase: FitPhase, when: str
             ) -> RunFault | None:  # fmt: skip
    """The fault of a stop asked for before or during a fit (a signal): the runs do not see it there."""
    reason = should_stop() if should_stop is not None else None
    if not reason:
        return None
    return RunFault(None, max(scenario.stop_of(p) for p in scenario.phases if p.name in phase.data),
                    f"{reason} {when} the fit phase '{phase.name}'")


def _fit_failed(scenario: Scenario, phase: FitPhase, error: BaseException) -> RunFault:
    """The fault of a fit that could not be made (singular data, a design matrix past its limit)."""
    return RunFault(None, max(scenario.stop_of(p) for p in scenario.phases if p.name in phase.data),
                    f"the fit phase '{phase.name}' failed ({type(error).__name__}: {error})")


def _metadata(local: Local, phase: SimulatePhase, run_name: str, system: System, master: Master,
              result: RunResult, folder: OutputFolder) -> dict[str, Any]:  # fmt: skip
    """A run's meta.json: what it ran (the user's paths, the network as it will be found once the folder is in
    place), how far it got, its columns' units and types, and what made it (the snapshot's digests, the code)."""
    scenario, snapshot = local.scenario, local.snapshot
    parameters = _user_parameters(local, phase, run_name, system, folder)
    fmus = {name: str(snapshot.fmus.get(name, path)) for name, path in system.fmus.items()}
    return {
        "scenario": scenario.name,
        "scenario_file": str(scenario.path),
        "phase": phase.name,
        "run": run_name,
        "complete": result.complete,
        "fault": None if result.fault is None else str(result.fault),
        "start": system.start, "stop": system.stop, "step": system.step, "steps": result.steps,
        "recorded_until": float(result.time[-1]) if len(result.time) else None,
        "algorithm": system.algorithm, "order": master.order,
        "fmus": {name: {"file": path, "guid": master.instances[name].md.guid,
                        "interface": master.instances[name].interface,
                        "fmi_version": master.instances[name].md.fmiVersion} for name, path in fmus.items()},
        "parameters": parameters,
        "connections": list(dict.fromkeys(c.text for c in system.connections)),  # an array's, once
        "unconnected_inputs": master.unconnected_inputs,
        **({"events": [event.record() for event in system.events]} if system.events else {}),
        **({"realtime": result.realtime} if result.realtime is not None else {}),
        "units": column_units(master, result.names),
        **column_types(result),
        "versions": versions(),
        "provenance": snapshot.record(),
    }  # fmt: skip


def _user_parameters(local: Local, phase: SimulatePhase, run_name: str, system: System, folder: OutputFolder
                     ) -> dict[str, dict[str, Any]]:  # fmt: skip
    """A run's parameters as the user gave them: where the run was given a copy of a file from the store, the
    user's path from the snapshot's own scenario (never guessed back from the copy, which files of the same bytes
    share); a network the pipeline writes, where it is found once the folder is in place."""
    theirs = local.snapshot.scenario
    their_phase = next(p for p in theirs.phases if p.name == phase.name)
    their_run = next(r for r in their_phase.runs if r.name == run_name)
    given = run_parameters(theirs, their_phase, their_run.parameters, None)
    if their_phase.network_file is not None:
        given.setdefault(their_phase.network_instance, {})["network_file"] = str(their_phase.network_file)
    copies = set(local.originals)
    return {instance: {k: (given.get(instance, {}).get(k, v) if isinstance(v, str) and v in copies else
                           folder.final(v) if isinstance(v, str) else v) for k, v in values.items()}
            for instance, values in system.parameters.items()}  # fmt: skip


def column_units(master: Master, names: list[str]) -> dict[str, str]:
    """The unit of each CSV column, from the FMUs' model descriptions: the variable's, else its declared type's
    ("1" where an FMU declares none)."""
    units = {"time": "s"}
    for name in names:
        instance, variable = name.split(".", 1)
        port = master.instances[instance].ports.get(variable)  # an FMI 3.0 array's element has the array's unit
        units[name] = port.unit if port is not None and port.unit else "1"
    return units


def _column(results: dict[str, RunResult], signal: Signal) -> dict[str, np.ndarray]:
    return {name: result.column(str(signal)) for name, result in results.items()}


def fit(phase: FitPhase, outcomes: dict[str, PhaseOutcome], path: Path, scenario: Scenario,
        should_stop: Callable[[], bool] | None = None) -> tuple[Path, dict[str, Any]]:  # fmt: skip
    """Train the network (or identify the limb model) on the records of the data phases and save it; report what
    the training reached (gradient epochs end early when ``should_stop`` says so)."""
    columns: dict[str, list[np.ndarray]] = {key: [] for key, _ in phase.signals}
    runs = []
    for data_phase in phase.data:
        for run_name, result in outcomes[data_phase].runs.items():
            missing = [str(s) for _, s in phase.signals if str(s) not in result.names]
            if missing:
                raise ValueError(f"{scenario.path}: phases.{phase.name}: signal(s) {', '.join(missing)} are not "
                                 f"recorded (add them to 'record')")  # fmt: skip
            keep = np.nonzero(result.time >= scenario.start + phase.skip - 1e-12)[0][::phase.decimate]
            for key, signal in phase.signals:
                columns[key].append(result.column(str(signal))[keep])
            runs.append(run_file_stem(data_phase, run_name))
    data = {key: np.concatenate(parts) for key, parts in columns.items()}
    if phase.model == "limb":
        return path, _fit_limb(phase, data, path, runs)
    Z, y = np.column_stack([data[f"inputs.{k}"] for k in phase.inputs]), data["target"]
    network = rbf_training.grid_for_data(tuple(phase.inputs), Z, phase.nodes_per_input, phase.width_scale,
                                         phase.margin)  # fmt: skip
    if len(y) * network.nodes > limits.MAX_DESIGN_VALUES:  # before numpy asks for the memory
        raise ValueError(f"{len(y):,} samples × {network.nodes:,} Gaussians are more than the "
                         f"{limits.MAX_DESIGN_VALUES:,} values a fit's design matrix may have (raise decimate)")
    if phase.method == "least_squares":
        network = rbf_training.fit_least_squares(network, Z, y, phase.ridge)
    else:
        network = rbf_training.train_gradient(network, Z, y, phase.epochs, phase.target_mse, should_stop)
    network.save(path)
    report = network.report
    return path, {
        "model": "network", "network": path.name, "inputs": list(phase.inputs), "target": str(phase.target),
        "runs": runs, "samples": report.samples, "nodes": network.nodes, "method": report.method,
        "epochs": report.epochs, "mse": report.mse, "rmse": float(np.sqrt(report.mse)),
        "target_mse": report.target_mse, "converged": report.converged, "ridge": report.ridge,
        "input_range": {n: [float(lo), float(hi)] for n, lo, hi in
                        zip(phase.inputs, network.input_low, network.input_high)},
        "output_range": list(network.output_range),
    }  # fmt: skip


def _fit_limb(phase: FitPhase, data: dict[str, np.ndarray], path: Path, runs: list[str]) -> dict[str, Any]:
    """Identify M_H, C_H and K_H(x) of eq. (8) (components.limb_identification) and save the limb model."""
    model = limb_identification.identify_limb(
        data["inputs.f"], data["inputs.x"], data["inputs.x_dot"], data["inputs.x_ddot"], data["target"],
        data["target_derivatives[1]"], data["target_derivatives[2]"],
        phase.nodes_per_input, phase.width_scale, phase.margin, phase.ridge,
    )  # fmt: skip
    model.save(path)
    report = model.report
    return {
        "model": "limb", "network": path.name, "inputs": list(phase.estimator_inputs), "target": str(phase.target),
        "runs": runs, "samples": report["samples"], "nodes": report["nodes"], "method": report["method"],
        "ridge": report["ridge"],
        "M_H": model.M_H, "C_H": model.C_H, "K_H_range": report["K_H_range"], "stiffness_floor": model.stiffness_floor,
        "rms_force_residual": report["rms_force_residual"],
        "relative_force_residual": report["relative_force_residual"],
        "input_range": {"x": list(model.x_range)}, "output_range": list(model.output_range),
    }  # fmt: skip


def _signals(scenario: Scenario, result: RunResult, with_estimate: bool) -> dict[str, np.ndarray]:
    spec = scenario.metrics
    signals = {key: result.column(str(getattr(spec, key))) for key in ("force", "position", "velocity", "intention")}
    for key in ("estimate", "outside"):
        signal = getattr(spec, key)
        if with_estimate and signal is not None and str(signal) in result.names:
            signals[key] = result.column(str(signal))
    return signals


def _phase_metrics(scenario: Scenario, outcomes: dict[str, PhaseOutcome], phase_name: str | None,
                   with_estimate: bool) -> dict[str, Any] | None:  # fmt: skip
    """The metrics of a phase's (first) run over the window, in the reported units; None if it did not complete."""
    outcome = outcomes.get(phase_name) if phase_name else None
    if outcome is None or not outcome.runs:
        return None
    result = next(iter(outcome.runs.values()))
    if not result.complete:
        return None
    spec = scenario.metrics
    signals = _signals(scenario, result, with_estimate)
    return {"phase": phase_name, **metric_functions.reported(metric_functions.phase_metrics(
        result.time, signals["force"], signals["position"], signals["velocity"], signals["intention"],
        spec.window, spec.omega, signals.get("estimate"), signals.get("outside")))}  # fmt: skip


def _safety(scenario: Scenario, outcomes: dict[str, PhaseOutcome]) -> dict[str, Any]:
    """Peak force and power of every run, from start to its end (or its fault), against the scenario's limits."""
    spec = scenario.metrics
    runs = {}
    for outcome in outcomes.values():
        for run_name, result in outcome.runs.items():
            if str(spec.force) not in result.names or str(spec.velocity) not in result.names:
                continue
            checked = metric_functions.safety(result.time, result.column(str(spec.force)),
                                              result.column(str(spec.velocity)), spec.max_force, spec.max_power)
            runs[run_file_stem(outcome.name, run_name)] = {**checked, "complete": result.complete}
    return {"max_force": spec.max_force, "max_power": spec.max_power, "runs": runs,
            "within_limits": all(r["within_limits"] for r in runs.values())}  # fmt: skip


def scenario_metrics(scenario: Scenario, outcomes: dict[str, PhaseOutcome], complete: bool) -> dict[str, Any]:
    """metrics.json: the report's phases measured over the window, the force reduction, the report's further cases
    alike, the safety check of every run, and the fits."""
    content: dict[str, Any] = {"scenario": scenario.name, "complete": complete}
    spec = scenario.metrics
    if spec is not None:
        content["window"] = list(spec.window)
    fits = {o.name: o.fit for o in outcomes.values() if o.fit is not None}
    report = scenario.report
    for key, phase_name in (("impedance", report.impedance), ("proposed", report.proposed),
                            ("proposed_adaptive", report.proposed_adaptive)):  # fmt: skip
        measured = _phase_metrics(scenario, outcomes, phase_name, with_estimate=key != "impedance")
        if measured is not None:
            content[key] = measured
    if "impedance" in content:
        for key, label in (("proposed", "force_reduction"), ("proposed_adaptive", "force_reduction_adaptive")):
            if key in content:
                content[label] = metric_functions.force_reduction(content["impedance"]["rms_force"],
                                                                  content[key]["rms_force"])  # fmt: skip
    cases = {}
    for case, (impedance, proposed) in report.cases.items():
        pair = {"impedance": _phase_metrics(scenario, outcomes, impedance, with_estimate=False),
                "proposed": _phase_metrics(scenario, outcomes, proposed, with_estimate=True)}
        cases[case] = {k: v for k, v in pair.items() if v is not None}
        if len(cases[case]) == 2:
            cases[case]["force_reduction"] = metric_functions.force_reduction(pair["impedance"]["rms_force"],
                                                                              pair["proposed"]["rms_force"])
    if cases:
        content["cases"] = cases
    if spec is not None:
        content["safety"] = _safety(scenario, outcomes)
    if fits:
        content["fit"] = copy.deepcopy(fits)
    paced = {run_file_stem(o.name, name): r.realtime for o in outcomes.values() for name, r in o.runs.items()
             if r.realtime is not None}  # fmt: skip
    if paced:
        content["realtime"] = paced
    if any(key in content for key in ("impedance", "proposed", "proposed_adaptive", "cases", "safety")):
        content["units"] = {name: unit for name, (unit, _) in metric_functions.REPORTED_UNITS.items()}
    return content


def draw(scenario: Scenario, outcomes: dict[str, PhaseOutcome], out: OutputFolder) -> list[Path]:
    """The paper's figures for the report's phases."""
    from orchestrator.report import (
        plots,  # matplotlib is a quarter of a second to import: not in runs that draw nothing (sweeps)
    )

    report, spec = scenario.report, scenario.metrics
    if spec is None:
        return []
    names = {kind: report.figures.get(kind, default) for kind, (default, _) in FIGURES.items()}
    paper = {kind: report.paper_figures.get(kind, figure) for kind, (_, figure) in FIGURES.items()}
    drawn = []
    phases = {"impedance": report.impedance, "proposed": report.proposed}
    results = {k: next(iter(outcomes[p].runs.values())) for k, p in phases.items() if p and outcomes.get(p)}
    label = scenario.name
    if "impedance" in results:
        r = results["impedance"]
        s = _signals(scenario, r, False)
        drawn.append(plots.trajectory(out.path(names["impedance_trajectory"]), plots.title_for(
            label, "desired and actual trajectory, impedance control", paper["impedance_trajectory"]),
            r.time, s["intention"], s["position"]))  # fmt: skip
        drawn.append(plots.force(out.path(names["impedance_force"]), plots.title_for(
            label, "interaction force, impedance control", paper["impedance_force"]),
            [("impedance", "impedance control", r.time, s["force"])]))  # fmt: skip
    if "proposed" in results:
        r = results["proposed"]
        s = _signals(scenario, r, True)
        drawn.append(plots.trajectory(out.path(names["proposed_trajectory"]), plots.title_for(
            label, "desired, estimated and actual trajectory, proposed method", paper["proposed_trajectory"]),
            r.time, s["intention"], s["position"], s.get("estimate")))  # fmt: skip
        drawn.append(plots.force(out.path(names["proposed_force"]), plots.title_for(
            label, "interaction force, proposed method", paper["proposed_force"]),
            [("proposed", "estimated intention", r.time, s["force"])]))  # fmt: skip
    if len(results) == 2:
        series = [(k, title, results[k].time, _signals(scenario, results[k], False)["force"])
                  for k, title in (("impedance", "impedance control"), ("proposed", "estimated intention"))]
        drawn.append(plots.force(out.path(names["force_comparison"]), plots.title_for(
            label, "interaction force, both controllers", paper["force_comparison"]), series))  # fmt: skip
    return drawn
