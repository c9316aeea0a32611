"""SSP 1.0 packages: export a scenario's predicting wiring for other FMI tools, and read one back to run it here.

A package holds ``SystemStructure.ssd`` (components, their connectors, connections, the default experiment and the
step size as an annotation), the FMUs in ``resources/`` (the estimator with its trained network baked in) and one
``ssv`` parameter set per component, all named ``initialValues`` and bound to their component (Ecos applies a set
only when asked for it by name, and merges sets of one name across components).
"""

from __future__ import annotations

import os
import shutil
import zipfile
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any
from xml.etree import ElementTree as ET

from orchestrator.core.fmi.archive import read_fmu
from orchestrator.core.master import Master, System
from orchestrator.core.structure import ports_of
from orchestrator.errors import InputError, quote
from orchestrator.process.owners import make_temporary
from orchestrator.scenario import Connection, FitPhase, Scenario, ScenarioError, Signal, SimulatePhase
from orchestrator.storage.names import inside, name_problem
from orchestrator.storage.outputs import OutputFolder, SubFolder

NS = {
    "ssd": "http://ssp-standard.org/SSP1/SystemStructureDescription",
    "ssc": "http://ssp-standard.org/SSP1/SystemStructureCommon",
    "ssv": "http://ssp-standard.org/SSP1/SystemStructureParameterValues",
}
PARAMETER_SET = "initialValues"
STEP_ANNOTATION = "org.phri-cosim.fixed-step"
PHRI_NS = "urn:phri-cosim:ssp"
for prefix, uri in {**NS, "phri": PHRI_NS}.items():
    ET.register_namespace(prefix, uri)


class SspError(InputError):
    """A package that cannot be read or run, with the reason."""


def _q(prefix: str, tag: str) -> str:
    return f"{{{NS[prefix]}}}{tag}"


@dataclass
class SspSystem:
    """What a package describes, with its FMUs extracted to ``directory``."""

    name: str
    fmus: dict[str, Path]
    parameters: dict[str, dict[str, Any]]
    connections: tuple[Connection, ...]
    start: float
    stop: float
    step: float
    directory: Path

    def system(
        self,
        algorithm: str = "jacobi",
        record: tuple[Signal, ...] = (),
        after_inputs: bool = False,
        echo_log: bool = False,
    ) -> System:
        return System(
            fmus=self.fmus,
            connections=self.connections,
            parameters=self.parameters,
            step=self.step,
            start=self.start,
            stop=self.stop,
            algorithm=algorithm,
            record=record,
            record_after_inputs=after_inputs,
            echo_log=echo_log,
        )

    def cleanup(self) -> None:
        shutil.rmtree(self.directory, ignore_errors=True)


# ---------------------------------------------------------------------------------------------------------------
# writing
# ---------------------------------------------------------------------------------------------------------------


def write_ssp(
    path: Path,
    name: str,
    fmus: dict[str, Path],
    parameters: dict[str, dict[str, Any]],
    connections: tuple[Connection, ...],
    start: float,
    stop: float,
    step: float,
) -> Path:
    """Write an SSP 1.0 package; ``parameters`` use the FMUs' own variable names (vectors already expanded).

    The package carries co-simulation FMUs with Real, Integer and Boolean connectors and parameter values of every
    type but Enumeration; anything else is refused with one line (:class:`SspError`) naming what and why."""
    descriptions = {instance: read_fmu(file, instance) for instance, file in fmus.items()}
    _exportable(descriptions, parameters, connections)
    resources: dict[Path, str] = {}  # one copy of each FMU file, however many instances use it
    for instance, file in fmus.items():
        source = Path(file).resolve()
        if source not in resources:
            arcname = f"resources/{descriptions[instance].coSimulation.modelIdentifier}.fmu"
            resources[source] = arcname if arcname not in resources.values() else arcname[:-4] + f"_{instance}.fmu"
    root = ET.Element(_q("ssd", "SystemStructureDescription"), {"version": "1.0", "name": name})
    system = ET.SubElement(root, _q("ssd", "System"), {"name": name})
    elements = ET.SubElement(system, _q("ssd", "Elements"))
    ssv_files: dict[str, bytes] = {}
    connected = {(c.source.instance, c.source.variable) for c in connections} | {
        (c.target.instance, c.target.variable) for c in connections
    }
    for instance, file in fmus.items():
        md = descriptions[instance]
        component = ET.SubElement(
            elements,
            _q("ssd", "Component"),
            {"name": instance, "type": "application/x-fmu-sharedlibrary", "source": resources[Path(file).resolve()]},
        )
        connectors = ET.SubElement(component, _q("ssd", "Connectors"))
        values = parameters.get(instance, {})
        for variable in md.modelVariables:
            kind = variable.causality
            if (
                kind in ("input", "output")
                and (instance, variable.name) in connected
                or kind == "parameter"
                and variable.name in values
            ):
                connector = ET.SubElement(connectors, _q("ssd", "Connector"), {"name": variable.name, "kind": kind})
                ET.SubElement(connector, _q("ssc", variable.type))
        if values:
            ssv_name = f"resources/{instance}.ssv"
            ssv_files[ssv_name] = _parameter_set(values, {v.name: v.type for v in md.modelVariables})
            bindings = ET.SubElement(component, _q("ssd", "ParameterBindings"))
            ET.SubElement(bindings, _q("ssd", "ParameterBinding"), {"source": ssv_name})
    links = ET.SubElement(system, _q("ssd", "Connections"))
    for c in connections:
        ET.SubElement(
            links,
            _q("ssd", "Connection"),
            {
                "startElement": c.source.instance,
                "startConnector": c.source.variable,
                "endElement": c.target.instance,
                "endConnector": c.target.variable,
            },
        )
    annotations = ET.SubElement(system, _q("ssd", "Annotations"))
    annotation = ET.SubElement(annotations, _q("ssc", "Annotation"), {"type": STEP_ANNOTATION})
    ET.SubElement(annotation, f"{{{PHRI_NS}}}FixedStepMaster", {"stepSize": repr(step)})
    ET.SubElement(root, _q("ssd", "DefaultExperiment"), {"startTime": repr(start), "stopTime": repr(stop)})

    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(path.name + ".tmp")
    with zipfile.ZipFile(tmp, "w", zipfile.ZIP_DEFLATED) as archive:
        archive.writestr("SystemStructure.ssd", ET.tostring(root, encoding="UTF-8", xml_declaration=True))
        for source, arcname in resources.items():
            archive.write(source, arcname)
        for arcname, data in ssv_files.items():
            archive.writestr(arcname, data)
    tmp.replace(path)
    return path


#: the connector types libcosim and Ecos both exchange (their String exchange is not tested here: refused)
CONNECTOR_TYPES = ("Real", "Integer", "Boolean")


def _exportable(
    descriptions: dict[str, Any], parameters: dict[str, dict[str, Any]], connections: tuple[Connection, ...]
) -> None:
    """Refuse what libcosim and Ecos cannot run: a Model Exchange FMU, a connector of another type."""
    for instance, md in descriptions.items():
        if md.coSimulation is None:
            raise SspError(
                f"fmus.{instance}: a Model Exchange FMU; libcosim and Ecos run co-simulation FMUs only, "
                f"so the package cannot carry it"
            )
    for connection in connections:
        kinds = [
            next(v.type for v in descriptions[signal.instance].modelVariables if v.name == signal.variable)
            for signal in (connection.source, connection.target)
        ]
        for signal, kind in zip((connection.source, connection.target), kinds):
            if kind not in CONNECTOR_TYPES:
                raise SspError(
                    f"connection '{connection.text}': {signal} is {kind}; the package carries "
                    f"{', '.join(CONNECTOR_TYPES)} connections only (libcosim and Ecos)"
                )
        if kinds[0] != kinds[1]:
            raise SspError(
                f"connection '{connection.text}': {kinds[0]} to {kinds[1]}; libcosim connects variables "
                f"of one type only, so the package cannot carry it"
            )
    for instance, values in parameters.items():
        kinds = {v.name: v.type for v in descriptions[instance].modelVariables}
        for name in values:
            if kinds.get(name) == "Enumeration":
                raise SspError(
                    f"parameters of '{instance}': {name} is an Enumeration; the package's parameter set "
                    f"does not carry enumerations"
                )


def _parameter_set(values: dict[str, Any], types: dict[str, str]) -> bytes:
    root = ET.Element(_q("ssv", "ParameterSet"), {"version": "1.0", "name": PARAMETER_SET})
    parameters = ET.SubElement(root, _q("ssv", "Parameters"))
    for name, value in values.items():
        parameter = ET.SubElement(parameters, _q("ssv", "Parameter"), {"name": name})
        kind = types[name]
        text = repr(float(value)) if kind == "Real" else str(value).lower() if kind == "Boolean" else str(value)
        ET.SubElement(parameter, _q("ssv", kind), {"value": text})
    return ET.tostring(root, encoding="UTF-8", xml_declaration=True)


# ---------------------------------------------------------------------------------------------------------------
# reading
# ---------------------------------------------------------------------------------------------------------------


def read_ssp(path: Path) -> SspSystem:
    """Extract a package and read its system; :class:`SspError` names what is wrong."""
    path = Path(path)
    if path.is_dir():
        raise SspError(f"{path}: is a folder, not an SSP file (give the .ssp archive)")
    if not path.is_file():
        raise SspError(f"{path}: SSP file not found")
    directory = make_temporary("phri-ssp-")  # named and recorded as this process's: a killed one's is removed
    try:
        try:
            with zipfile.ZipFile(path) as archive:
                for member in archive.namelist():
                    try:
                        inside(directory, member.rstrip("/"))
                    except ValueError:
                        raise SspError(
                            f"{path}: archive entry {quote(member)} would extract outside its folder"
                        ) from None
                archive.extractall(directory)
        except zipfile.BadZipFile:
            raise SspError(f"{path}: not an SSP package (not a zip file)") from None
        except (EOFError, OSError) as error:
            raise SspError(f"{path}: not a readable SSP package ({error})") from None
        ssd = directory / "SystemStructure.ssd"
        if not ssd.is_file():
            raise SspError(f"{path}: no SystemStructure.ssd in the package")
        try:
            root = ET.parse(ssd).getroot()
        except ET.ParseError as error:
            raise SspError(f"{path}: SystemStructure.ssd is not valid XML ({error})") from None
        system = root.find(_q("ssd", "System"))
        if system is None:
            raise SspError(f"{path}: SystemStructure.ssd has no System")
        fmus, parameters = {}, {}
        for component in system.iterfind(f"{_q('ssd', 'Elements')}/{_q('ssd', 'Component')}"):
            name = component.get("name")
            source = component.get("source", "")
            if not name or not source or ".." in Path(source).parts or Path(source).is_absolute():
                raise SspError(
                    f"{path}: a component needs a name and a source inside the package, not "
                    f"{quote(name)} from {quote(source)}"
                )
            fmus[name] = directory / source
            values: dict[str, Any] = {}
            for binding in component.iterfind(f"{_q('ssd', 'ParameterBindings')}/{_q('ssd', 'ParameterBinding')}"):
                values.update(_read_parameter_set(directory / binding.get("source", ""), path))
            parameters[name] = values
        connections = tuple(
            Connection(
                Signal(c.get("startElement"), c.get("startConnector")),
                Signal(c.get("endElement"), c.get("endConnector")),
                f"{c.get('startElement')}.{c.get('startConnector')} -> {c.get('endElement')}.{c.get('endConnector')}",
            )
            for c in system.iterfind(f"{_q('ssd', 'Connections')}/{_q('ssd', 'Connection')}")
        )
        experiment = root.find(_q("ssd", "DefaultExperiment"))
        start = _float(experiment.get("startTime", "0") if experiment is not None else "0", "startTime", path)
        stop = (
            _float(experiment.get("stopTime"), "stopTime", path)
            if experiment is not None and experiment.get("stopTime")
            else None
        )
        step_element = system.find(
            f"{_q('ssd', 'Annotations')}/{_q('ssc', 'Annotation')}[@type='{STEP_ANNOTATION}']"
            f"/{{{PHRI_NS}}}FixedStepMaster"
        )
        step = _float(step_element.get("stepSize"), "stepSize", path) if step_element is not None else None
        if stop is None or step is None:
            raise SspError(
                f"{path}: the package gives no {'stop time' if stop is None else 'step size'}; pass --stop / --step"
            )
        name = root.get("name", path.stem)
        if name_problem(name):
            name = "system"  # the package's own name cannot name a file here
        return SspSystem(name, fmus, parameters, connections, start, stop, step, directory)
    except Exception:
        shutil.rmtree(directory, ignore_errors=True)
        raise


def _float(text: str | None, field: str, package: Path) -> float:
    try:
        value = float(text)
    except (TypeError, ValueError):
        raise SspError(f"{package}: {field} must be a number, not {quote(text)}") from None
    if value != value or value in (float("inf"), float("-inf")):
        raise SspError(f"{package}: {field} must be finite, not {quote(text)}")
    return value


def _read_parameter_set(file: Path, package: Path) -> dict[str, Any]:
    if not file.is_file():
        raise SspError(f"{package}: parameter set {file.name} is missing from the package")
    values: dict[str, Any] = {}
    try:
        root = ET.parse(file).getroot()
    except ET.ParseError as error:
        raise SspError(f"{package}: parameter set {file.name} is not valid XML ({error})") from None
    for parameter in root.iterfind(f"{_q('ssv', 'Parameters')}/{_q('ssv', 'Parameter')}"):
        for kind, convert in (("Real", float), ("Integer", int), ("Boolean", lambda v: v == "true"), ("String", str)):
            element = parameter.find(_q("ssv", kind))
            if element is not None:
                try:
                    values[parameter.get("name")] = convert(element.get("value"))
                except (TypeError, ValueError):
                    raise SspError(
                        f"{package}: parameter set {file.name}: {quote(parameter.get('name'))} is not a "
                        f"{kind}: {quote(element.get('value'))}"
                    ) from None
    return values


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
