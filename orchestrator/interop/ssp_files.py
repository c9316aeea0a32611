"""SSP 1.0 packages as files: a system's structure (``SystemStructure.ssd``), its parameter set and its FMUs
written into a package, and a package read back and checked into an :class:`SspSystem` the master runs."""

from __future__ import annotations

import shutil
import zipfile
from dataclasses import dataclass
from pathlib import Path
from typing import Any
from xml.etree import ElementTree as ET

from orchestrator.core.fmi.archive import read_fmu
from orchestrator.core.master import System
from orchestrator.errors import InputError, quote
from orchestrator.process.owners import make_temporary
from orchestrator.scenario.types import Connection, Signal
from orchestrator.storage.names import inside, name_problem

NS = {
    "ssd": "http://ssp-standard.org/SSP1/SystemStructureDescription",
    "ssc": "http://ssp-standard.org/SSP1/SystemStructureCommon",
    "ssv": "http://ssp-standard.org/SSP1/SystemStructureParameterValues",
}


PARAMETER_SET = "initialValues"


STEP_ANNOTATION = "org.phri-cosim.fixed-step"


PHRI_NS = "urn:phri-cosim:ssp"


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
