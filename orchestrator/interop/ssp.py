"""SSP 1.0 packages: export a scenario's predicting wiring for other FMI tools, and read one back to run it here
(the files themselves: :mod:`.ssp_files`).

A package holds ``SystemStructure.ssd`` (components, their connectors, connections, the default experiment and the
step size as an annotation), the FMUs in ``resources/`` (the estimator with its trained network baked in) and one
``ssv`` parameter set per component, all named ``initialValues`` and bound to their component (Ecos applies a set
only when asked for it by name, and merges sets of one name across components).
"""

from __future__ import annotations

import os
from collections.abc import Callable
from pathlib import Path
from xml.etree import ElementTree as ET

from orchestrator.core.fmi.archive import read_fmu
from orchestrator.core.master import Master, System
from orchestrator.core.structure import ports_of
from orchestrator.interop.ssp_files import NS, PHRI_NS, SspError, read_ssp, write_ssp  # noqa: F401 - the SSP names, here too
from orchestrator.scenario.types import FitPhase, Scenario, Signal, SimulatePhase
from orchestrator.scenario.where import ScenarioError
from orchestrator.storage.outputs import OutputFolder, SubFolder

for prefix, uri in {**NS, "phri": PHRI_NS}.items():
    ET.register_namespace(prefix, uri)


# ---------------------------------------------------------------------------------------------------------------
# writing
# ---------------------------------------------------------------------------------------------------------------


# ---------------------------------------------------------------------------------------------------------------
# reading
# ---------------------------------------------------------------------------------------------------------------


# ---------------------------------------------------------------------------------------------------------------
# export of a scenario
# ---------------------------------------------------------------------------------------------------------------


def refuse_events(scenario: Scenario) -> None:
    """SSP describes a system, not what happens to it during a run: a scenario with events is refused, not exported
    without them (a package that ran otherwise than its scenario says)."""
    phases = [p for p in scenario.phases if isinstance(p, SimulatePhase) and p.events]
    where, count = (
        ("events", len(scenario.events))
        if scenario.events
        else (f"phases.{phases[0].name}.events", len(phases[0].events))
        if phases
        else (None, 0)
    )
    if where is not None:
        raise ScenarioError(
            scenario.path,
            where,
            f"{count} event(s): SSP has no events, so export-ssp cannot carry "
            f"them; export the scenario without 'events'",
        )


def predicting_phase(scenario: Scenario) -> SimulatePhase:
    """The phase the export describes: the report's 'proposed' phase, else the last simulate phase."""
    simulates = [p for p in scenario.phases if isinstance(p, SimulatePhase)]
    chosen = [p for p in simulates if p.name == scenario.report.proposed] or simulates[-1:]
    if not chosen:
        raise ScenarioError(scenario.path, "phases", "no simulate phase to export")
    return chosen[0]


def jacobi_caveat(scenario: Scenario) -> str | None:
    """What to say, before any training, of a scenario written for another algorithm than the package's: libcosim and
    Ecos are Jacobi masters, and the package's reference run is its system under Jacobi, where each feedthrough
    connection carries a step of delay (case 1's loop diverges so: docs/fmus-in-other-tools.md)."""
    if scenario.algorithm == "jacobi":
        return None
    return (
        f"{scenario.path}: algorithm: {scenario.algorithm}, but the package runs under jacobi (libcosim, Ecos), "
        f"with a step of delay on each feedthrough connection, and a loop tuned without it may diverge; "
        f"scenarios/case1_jacobi.yaml is case 1 made for jacobi"
    )


def export(
    scenario: Scenario,
    out: Path,
    progress=None,
    should_stop=None,
    verbose=None,
    note: Callable[[str], None] | None = None,
) -> tuple[Path, Path]:
    """Write ``out/system.ssp`` and ``out/reference.csv``, the orchestrator's Jacobi trace of that package.

    ``reference.csv`` samples each communication point before the new inputs are set (as libcosim's observer
    does); ``reference_after_inputs.csv`` after (as Ecos samples). The dynamics are the same run; only feedthrough
    outputs differ between the two files.

    A phase that takes its network from a fit phase needs that fit: the phases it depends on are run first, into
    ``out/training/``. Everything is written through a staging folder that replaces ``out`` at the end; a fault in
    the training or the reference runs raises :class:`RunFault` and leaves ``out`` as it was.
    ``note``: told :func:`jacobi_caveat` once the inputs and ``out`` are checked, before any training.
    """
    from orchestrator.pipeline import phases as pipeline

    refuse_events(scenario)

    phase = predicting_phase(scenario)
    if isinstance(out, (OutputFolder, SubFolder)):  # a folder the caller has open (the bench's)
        pipeline.check(scenario, out.target)
        _export_into(scenario, phase, out, progress, should_stop, verbose)
        return out.target / "system.ssp", out.target / "reference.csv"
    pipeline.check(scenario, Path(out))
    about = {"command": "export-ssp", "scenario": str(scenario.path)}
    with OutputFolder(out, pipeline.inputs(scenario), about=about) as folder:
        caveat = jacobi_caveat(scenario)
        if note is not None and caveat is not None:
            note(caveat)
        _export_into(scenario, phase, folder, progress, should_stop, verbose)
        folder.commit()
    return folder.target / "system.ssp", folder.target / "reference.csv"


def _export_into(
    scenario: Scenario, phase: SimulatePhase, folder: OutputFolder | SubFolder, progress, should_stop, verbose
) -> None:
    from fmus.build import bake_network
    from orchestrator.core.master import RunFault
    from orchestrator.pipeline import phases as pipeline
    from orchestrator.storage.results import write_csv

    files = pipeline.fmu_files(scenario)
    network = phase.network_file
    if phase.network_from is not None:
        network = _train_for(scenario, phase.network_from, folder.sub("training"), progress, should_stop, verbose)
    parameters = pipeline.run_parameters(scenario, phase, phase.runs[0].parameters, None)
    if network is not None:
        estimator = phase.network_instance
        baked = folder.path(f"fmus/{Path(files[estimator]).stem}-trained.fmu")
        files = {**files, estimator: bake_network(files[estimator], network, baked)}
        parameters = {k: dict(v) for k, v in parameters.items()}
        parameters.get(estimator, {}).pop("network_file", None)  # the baked FMU uses its own network
    stop = scenario.stop_of(phase)
    master = Master(
        System(
            fmus=files,
            connections=scenario.connections,
            parameters=parameters,
            step=scenario.step,
            start=scenario.start,
            stop=stop,
            **pipeline.fmu_options(scenario),
        )
    )
    for name, slave in master.instances.items():
        if slave.interface == "model-exchange":
            raise SspError(
                f"{scenario.path}: fmus.{name}: runs as Model Exchange in this scenario; libcosim and "
                f"Ecos run co-simulation FMUs only, so the package cannot carry it"
            )
        if slave.md.fmiVersion != "2.0":  # measured: docs/fmus.md, "FMI 3.0", "In libcosim and Ecos"
            raise SspError(
                f"{scenario.path}: fmus.{name}: an FMI {slave.md.fmiVersion} FMU; the export writes "
                f"packages of FMI 2.0 FMUs for libcosim and Ecos, and neither runs FMI 3.0 systems of "
                f"arrays (libcosim cannot load an FMI 3.0 FMU; Ecos reads an array as one value): export "
                f"the scenario with the FMI 2.0 FMUs"
            )
    try:  # the connections as the master checked them: a whole vector's name stands for its elements
        ssp_path = write_ssp(
            folder.path("system.ssp"),
            scenario.name,
            files,
            master.start_values(),
            master.system.connections,
            scenario.start,
            stop,
            scenario.step,
        )
    except SspError as error:
        raise SspError(f"{scenario.path}: {error}") from None
    package = read_ssp(ssp_path)
    trained = progress.done if progress is not None and hasattr(progress, "done") else 0
    steps = Master(package.system()).steps if progress is not None else 0
    try:
        masters = [
            Master(package.system("jacobi", scenario.record, after, verbose is not None)) for after in (False, True)
        ]
        results = [
            master.run(None if progress is None else (lambda n, o=trained + k * steps: progress(o + n)), should_stop)
            for k, master in enumerate(masters)
        ]
    finally:
        package.cleanup()
    for result in results:
        if not result.complete:
            # the hint before the cause: a message is cut at 300 characters, and the cause can be long
            hint = (
                f" (the scenario is {scenario.algorithm}'s; scenarios/case1_jacobi.yaml is case 1 made for jacobi)"
                if jacobi_caveat(scenario)
                else ""
            )
            raise RunFault(
                result.fault.instance,
                result.fault.time,
                f"the reference run of the package under jacobi failed{hint}: {result.fault.cause}",
            )
    write_csv(folder.path("reference.csv"), results[0])
    write_csv(folder.path("reference_after_inputs.csv"), results[1])
    from orchestrator.pipeline.phases import column_units
    from orchestrator.storage.results import write_json

    reference_master = masters[0]
    write_json(
        folder.path("reference.meta.json"),
        {
            "package": "system.ssp",
            "traces": ["reference.csv", "reference_after_inputs.csv"],
            "sampled": {
                "reference.csv": "after each step, before the new inputs are set (as libcosim)",
                "reference_after_inputs.csv": "after the new inputs are set (as Ecos)",
            },
            "units": column_units(reference_master, results[0].names),
        },
    )


def _train_for(scenario: Scenario, fit_name: str, out: SubFolder, progress, should_stop, verbose=None) -> Path:
    """Run the simulate phases the fit needs, and the fit, as a scenario of their own."""
    from dataclasses import replace

    from orchestrator.core.master import RunFault
    from orchestrator.pipeline import phases as pipeline

    fit = next(p for p in scenario.phases if isinstance(p, FitPhase) and p.name == fit_name)
    needed = [p for p in scenario.phases if p.name in fit.data] + [fit]
    training = replace(
        scenario,
        phases=tuple(needed),
        report=replace(scenario.report, impedance=None, proposed=None, proposed_adaptive=None),
    )
    outcome = pipeline.run(training, out, progress, should_stop, verbose=verbose)
    if not outcome.complete:
        fault = outcome.fault
        raise RunFault(fault.instance, fault.time, f"the training for the export failed: {fault.cause}")
    return out.staging / f"{fit_name}.npz"


def run_ssp(
    path: Path,
    out: Path | None,
    algorithm: str = "jacobi",
    record: tuple[Signal, ...] | None = None,
    progress=None,
    should_stop=None,
    verbose: bool = False,
) -> tuple[Path, bool, str | None]:
    """Run a package with this master; record every Real output unless told otherwise."""
    from orchestrator.storage.results import versions, write_csv, write_json

    package = read_ssp(path)
    try:
        out = Path(out) if out is not None else Path("results") / package.name
        if record is None:  # every Real output of every component (an FMI 3.0 Float32 or Float64 array's elements)
            record = tuple(
                Signal(name, port.name)
                for name, file in package.fmus.items()
                for port in ports_of(read_fmu(file, name)).values()
                if port.causality == "output" and port.type == "Real"
            )
        system = package.system(algorithm, record, echo_log=verbose)
        master = Master(system)
        about = {"command": "run-ssp", "ssp": str(path)}
        # the package and any file its parameters name (a network, a trajectory table) are inputs: never inside
        read = [Path(path)] + [
            Path(value)
            for values in system.parameters.values()
            for value in values.values()
            if isinstance(value, str) and value and os.path.isfile(value)
        ]
        with OutputFolder(out, read, about=about) as folder:  # locked before the run: its results go there
            if progress is not None and hasattr(progress, "start"):
                progress.start(master.steps)
            result = master.run(progress, should_stop)
            if not result.complete and result.steps == 0 and should_stop is not None and should_stop():
                from orchestrator.pipeline.phases import StoppedBeforeStart

                raise StoppedBeforeStart(str(should_stop()))  # nothing run: the target stays as it was
            csv = folder.path(f"{package.name}.csv")
            write_csv(csv, result)
            from orchestrator.pipeline.phases import column_units

            write_json(
                folder.path(f"{package.name}.meta.json"),
                {
                    "ssp": str(path),
                    "algorithm": algorithm,
                    "start": system.start,
                    "stop": system.stop,
                    "step": system.step,
                    "steps": result.steps,
                    "complete": result.complete,
                    "fault": None if result.fault is None else str(result.fault),
                    "parameters": system.parameters,
                    "units": column_units(master, result.names),
                    "versions": versions(),
                },
            )
            folder.commit()
    finally:
        package.cleanup()
    return Path(folder.final(csv)), result.complete, None if result.fault is None else str(result.fault)
