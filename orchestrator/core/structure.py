"""The system's structure: which FMUs, which connections, which parameters and records, and every check of them
that can be made before anything is instantiated (libcosim's "system structure").

:func:`build` reads each FMU (:mod:`orchestrator.core.fmi.archive`), makes its slave (co-simulation or model exchange),
checks the connections, parameters and records against the model descriptions, and notes on each slave which of
its inputs are set and which outputs read, per FMI base type. :func:`graph_order` orders the instances along their
feedthrough connections.
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Callable

from orchestrator.core import limits
from orchestrator.core.fmi import cosim3 as fmi3
from orchestrator.core.fmi.archive import read_fmu
from orchestrator.core.fmi.cosim2 import Fmi2CoSimulationSlave
from orchestrator.core.fmi.cosim3 import Fmi3CoSimulationSlave
from orchestrator.core.fmi.model_exchange import Fmi2ModelExchangeSlave, Fmi3ModelExchangeSlave
from orchestrator.core.fmi.ports import BASE_TYPE, Port
from orchestrator.core.fmi.ports import port_of as slave_port
from orchestrator.core.fmi.slave import Slave
from orchestrator.core.system_types import AlgebraicLoops, Connection, Event, Integration, Signal, steps_between
from orchestrator.core.values import a_or_an, convert, elements, expand, type_problem, value_problem
from orchestrator.errors import SetupError, suggest


@dataclass
class System:
    """What the master runs: FMU files per instance, parameters, connections, the time grid, what to record."""

    fmus: dict[str, Path]
    connections: tuple[Connection, ...]
    parameters: dict[str, dict[str, Any]] = field(default_factory=dict)
    step: float = 1e-3
    start: float = 0.0
    stop: float = 1.0
    algorithm: str = "gauss-seidel"
    order: tuple[str, ...] | None = None
    record: tuple[Signal, ...] = ()
    record_every: int = 1
    #: jacobi only: record the outputs after the new inputs are set (as Ecos samples), not before (as libcosim)
    record_after_inputs: bool = False
    #: instance → an FMU whose inputs and outputs the instance's FMU must offer (a swapped-in component)
    interfaces: dict[str, Path] = field(default_factory=dict)
    #: print every message the FMUs log to stderr (-v), not only keep the last ones for a fault's message
    echo_log: bool = False
    #: where the run's rows go as they are recorded (memory stays flat however long the run); None: in memory
    trace_path: Path | None = None
    #: instance → the FMI interface it runs through (co-simulation, model-exchange); absent: co-simulation if the
    #: FMU has it, else model exchange
    run_as: dict[str, str] = field(default_factory=dict)
    #: instance → how a Model Exchange instance is integrated (absent: CVode with fmpy's defaults)
    integration: dict[str, Integration] = field(default_factory=dict)
    #: an FMU archive's largest uncompressed size and entry count (a scenario's limits.max_fmu_bytes, _entries)
    max_fmu_bytes: int = limits.MAX_FMU_BYTES
    max_fmu_entries: int = limits.MAX_FMU_ENTRIES
    #: steps of one run, a Model Exchange FMU's Euler steps too (a scenario's limits.max_steps)
    max_steps: int = limits.MAX_STEPS
    #: how an algebraic loop is solved at each communication point (orchestrator.core.algorithms.FixedPoint); None: an
    #: algebraic loop is refused
    algebraic_loops: AlgebraicLoops | None = None
    #: the scenario's events (orchestrator.core.events), applied at their communication points
    events: tuple[Event, ...] = ()
    #: pace the steps to the wall clock (orchestrator.core.pacing.RealTime); None: as fast as the machine allows
    realtime: Any = None


def build(system: System) -> dict[str, Slave]:
    """The slaves of the system, checked: every problem found is in the :class:`SetupError`, one line each."""
    problems: list[str] = []
    slaves: dict[str, Slave] = {}
    for name, path in system.fmus.items():
        try:
            slaves[name] = _slave(system, name, path)
        except SetupError as error:
            problems += error.problems
    if not problems:
        problems += _check_interfaces(system, slaves)
    if not problems:
        problems += _check_connections(system, slaves)
        problems += _check_parameters(system, slaves)
        problems += _check_record(system, slaves)
    if problems:
        raise SetupError(problems)
    return slaves


#: the kind of slave for an FMU's FMI version and the interface it runs through (a new kind: a subclass of
#: :class:`~orchestrator.core.fmi.slave.Slave`, named here)
SLAVE_KINDS: dict[tuple[str, str], Callable[..., Slave]] = {
    ("2.0", "co-simulation"): Fmi2CoSimulationSlave,
    ("3.0", "co-simulation"): Fmi3CoSimulationSlave,
    ("2.0", "model-exchange"): Fmi2ModelExchangeSlave,
    ("3.0", "model-exchange"): Fmi3ModelExchangeSlave,
}


def _slave(system: System, name: str, path: Path) -> Slave:
    md = read_fmu(path, name, system.max_fmu_bytes, system.max_fmu_entries)
    where = f"fmus.{name}"
    run_as = system.run_as.get(name) or ("co-simulation" if md.coSimulation is not None else "model-exchange")
    if run_as == "co-simulation":
        if md.coSimulation is None:
            raise SetupError(
                [
                    f"{where}.run_as: {Path(path).name} has no co-simulation interface (Model Exchange "
                    f"only); give run_as: model-exchange"
                ]
            )
        if name in system.integration:
            raise SetupError([f"{where}.solver: integrates a Model Exchange FMU; this one runs as co-simulation"])
        return SLAVE_KINDS[md.fmiVersion, run_as](name, path, md)
    if md.modelExchange is None:
        raise SetupError([f"{where}.run_as: {Path(path).name} has no model exchange interface (co-simulation only)"])
    integration = system.integration.get(name, Integration())
    if integration.step is not None:
        ratio = system.step / integration.step
        if integration.step > system.step or not math.isclose(ratio, round(ratio), rel_tol=1e-9):
            raise SetupError(
                [
                    f"{where}.solver.step: {integration.step:g} s does not divide the communication step "
                    f"{system.step:g} s into whole steps"
                ]
            )
        total = ratio * steps_between(system.start, system.stop, system.step)
        if ratio > limits.MAX_SUBSTEPS or total > system.max_steps:
            raise SetupError(
                [
                    f"{where}.solver.step: {integration.step:g} s makes {ratio:.3g} Euler steps per "
                    f"communication step and {total:.3g} in the run, more than {limits.MAX_SUBSTEPS:.0e} "
                    f"per step or {system.max_steps:.3g} in all (limits.max_steps)"
                ]
            )
    return SLAVE_KINDS[md.fmiVersion, run_as](name, path, md, integration, system.step, system.start, system.stop)


def _port(slaves: dict[str, Slave], signal: Signal, where: str, problems: list[str]) -> Port | None:
    slave = slaves.get(signal.instance)
    if slave is None:
        problems.append(f"{where}: no FMU instance '{signal.instance}'{suggest(signal.instance, list(slaves))}")
        return None
    port = slave.ports.get(signal.variable)
    if port is None:
        problems.append(
            f"{where}: FMU '{signal.instance}' has no variable '{signal.variable}'"
            f"{suggest(signal.variable, names(slave.ports))}"
        )
    return port


def names(ports: dict[str, Port]) -> list[str]:
    """What a scenario may name: every port, and each array's or vector's whole name."""
    return list(dict.fromkeys([*ports, *(re.sub(r"\[[\d,]+\]$", "", name) for name in ports)]))


def _check_interfaces(system: System, slaves: dict[str, Slave]) -> list[str]:
    problems = []
    for name, reference in system.interfaces.items():
        slave = slaves[name]
        differences = port_differences(
            read_fmu(reference, name, system.max_fmu_bytes, system.max_fmu_entries), slave.md
        )
        if differences:
            problems.append(
                f"fmus.{name}: {slave.path.name} cannot replace {Path(reference).name}: " + "; ".join(differences)
            )
    return problems


def _check_connections(system: System, slaves: dict[str, Slave]) -> list[str]:
    """Each connection checked, a whole array's element by element (one line for the connection); the system's
    connections are then the element connections, each keeping its place in the scenario's list, for messages."""
    problems: list[str] = []
    sources: dict[tuple[str, str], str] = {}
    expanded: list[Connection] = []
    for number, given in enumerate(system.connections, start=1):
        number = given.index or number
        where = f"connections[{number}] '{given.text}'"
        pairs = _element_pairs(given, slaves, where, problems)
        found = len(problems)
        for source_name, target_name in pairs or []:
            connection = Connection(
                Signal(given.source.instance, source_name),
                Signal(given.target.instance, target_name),
                given.text,
                number,
            )
            expanded.append(connection)
            source = _port(slaves, connection.source, where, problems)
            target = _port(slaves, connection.target, where, problems)
            if source is None or target is None:
                break
            if source.causality != "output":
                problems.append(f"{where}: {connection.source} is {a_or_an(source.causality)}, not an output")
            if target.causality != "input":
                problems.append(f"{where}: {connection.target} is {a_or_an(target.causality)}, not an input")
            mismatch = type_problem(source, target)
            if mismatch:
                problems.append(
                    f"{where}: {connection.source} is {source.fmi_type or source.type} but "
                    f"{connection.target} is {target.fmi_type or target.type}: {mismatch}"
                )
            key = (connection.target.instance, connection.target.variable)
            if key in sources:
                problems.append(f"{where}: {connection.target} already has a source ({sources[key]})")
            sources[key] = connection.text
            if len(problems) > found:
                break  # one element's problems say what is wrong with the whole connection
            if key[1] not in slaves[key[0]].inputs[BASE_TYPE[target.type]]:  # connected, whatever else is wrong
                slaves[key[0]].inputs[BASE_TYPE[target.type]].append(key[1])
                _read(slaves[connection.source.instance], source)
    system.connections = tuple(expanded)
    return problems


def _read(slave: Slave, port: Port) -> None:
    """The output is read at every communication point."""
    outputs = slave.outputs[BASE_TYPE[port.type]]
    if port.name not in outputs:
        outputs.append(port.name)


def _check_record(system: System, slaves: dict[str, Slave]) -> list[str]:
    """Each recorded signal checked; a whole array's name stands for its elements, one line for the name when they
    cannot be recorded (the system's record is then the elements, each once). Any variable may be recorded, as FMI
    lets a master read any variable: an output is read in the exchange, a connected input is the value set, and
    anything else (a local, a parameter, a calculated parameter, an unconnected input, an alias by any of its names)
    is read when a row is recorded."""
    problems: list[str] = []
    record: dict[Signal, None] = {}
    for number, given in enumerate(system.record, start=1):
        named = elements(slaves[given.instance].ports, given.variable) if given.instance in slaves else []
        for signal in [Signal(given.instance, name) for name in named] if named else [given]:
            found = len(problems)
            port = _port(slaves, signal, f"record[{number}] '{given}'", problems)
            if port is None:
                break
            if port.type not in BASE_TYPE:
                problems.append(
                    f"record[{number}]: {signal} is an FMI 3.0 {port.type}: this master does not record "
                    f"{port.type} variables"
                )
            elif port.causality == "output":
                _read(slaves[signal.instance], port)
            elif (
                port.causality != "input" or signal.variable not in slaves[signal.instance].inputs[BASE_TYPE[port.type]]
            ):
                probes = slaves[signal.instance].probes[BASE_TYPE[port.type]]  # any variable an FMU exposes
                if port.name not in probes:
                    probes.append(port.name)
            if len(problems) > found:
                break
            record[signal] = None
    system.record = tuple(record)
    return problems


def recordable(slaves: dict[str, Slave]) -> list[str]:
    """Every variable a run can record, as 'instance.variable (causality, unit)': any variable of a type the master
    exchanges, whatever its causality (aliases by each of their names; an array by its elements)."""
    return [
        f"{name}.{port.name} ({port.causality}{', ' + port.unit if port.unit else ''})"
        for name, slave in slaves.items()
        for port in slave.ports.values()
        if port.type in BASE_TYPE
    ]


def _check_parameters(system: System, slaves: dict[str, Slave]) -> list[str]:
    """The parameters and start values the scenario gives, checked against each FMU's declarations (its variable,
    its causality, its type, a list setting ``name[1]`` … ``name[n]``, its declared range) and kept on the slave."""
    problems: list[str] = []
    for name, values in system.parameters.items():
        slave = slaves.get(name)
        if slave is None:
            problems.append(f"parameters.{name}: no FMU instance '{name}'{suggest(name, list(slaves))}")
            continue
        for variable, value in values.items():
            where = f"parameters of '{name}': {variable}"
            expanded = expand(variable, value, slave.ports)
            if expanded is None:
                problems.append(
                    f"{where}: FMU '{name}' has no parameter '{variable}'{suggest(variable, names(slave.ports))}"
                )
                continue
            if isinstance(expanded, str):
                problems.append(f"{where}: {expanded}")
                continue
            for element, element_value in expanded:
                port = slave.ports[element]
                problem = value_problem(port, element_value)
                if problem:
                    problems.append(f"{where}: '{element}' {problem}")
                else:
                    slave.start_values.append((port, convert(element_value, port.type)))
    return problems


def graph_order(system: System, slaves: dict[str, Slave]) -> list[str] | None:
    """Topological order of the feedthrough graph; ties keep the order of the fmus section. None where the instances
    form a cycle: the model structure then decides, output by output, whether there is a loop (orchestrator.core.schedule)."""
    names = list(slaves)
    depends: dict[str, set[str]] = {n: set() for n in names}
    for connection in system.connections:
        target = slaves[connection.target.instance]
        if connection.target.variable in target.feedthrough_inputs:
            depends[target.name].add(connection.source.instance)
    order: list[str] = []
    while len(order) < len(names):
        ready = [n for n in names if n not in order and depends[n] <= set(order)]
        if not ready:
            return None
        order.append(ready[0])
    return order


def port_differences(reference: Any, candidate: Any) -> list[str]:
    """What ``candidate`` lacks to stand in for ``reference`` (its inputs and outputs by name, causality and type,
    an FMI 3.0 array as its elements and Float64 a Real), one entry per kind of difference, each naming its ports:
    'missing outputs f_axis, x_Hd'."""
    offered = ports_of(candidate)
    groups: dict[str, list[str]] = {}
    for port in ports_of(reference).values():
        if port.causality not in ("input", "output"):
            continue
        other = offered.get(port.name)
        if other is None:
            groups.setdefault(f"missing {port.causality}s", []).append(port.name)
        elif other.causality != port.causality:
            groups.setdefault(f"{other.causality}s, not {port.causality}s", []).append(port.name)
        elif other.type != port.type:
            groups.setdefault(f"{other.type}, not {port.type}", []).append(port.name)
    return [
        f"{kind} {', '.join(names[:3])}{f' and {len(names) - 3} more' if len(names) > 3 else ''}"
        for kind, names in sorted(groups.items(), key=lambda item: not item[0].startswith("missing"))
    ]


def ports_of(md: Any) -> dict[str, Port]:
    """A model description's variables as the master's ports, of either FMI version."""
    return fmi3.ports(md) if md.fmiVersion == "3.0" else {v.name: slave_port(v) for v in md.modelVariables}


def _element_pairs(
    connection: Connection, slaves: dict[str, Slave], where: str, problems: list[str]
) -> list[tuple[str, str]] | None:
    """The (source, target) variables a connection stands for: itself, or a whole array's (or an FMI 2.0 vector's)
    elements pair by pair (``arm.x -> human.x``); None after a problem noted (sizes, or an unknown name beside a
    whole one, said alone)."""
    ends = (connection.source, connection.target)
    pair = [elements(slaves[s.instance].ports, s.variable) if s.instance in slaves else [] for s in ends]
    whole = [named != [signal.variable] for named, signal in zip(pair, ends)]  # an array's name, or unknown
    if not any(whole) or not pair[0] and not pair[1]:
        return [(connection.source.variable, connection.target.variable)]  # ports, or both unknown: checked as such
    if not pair[0] or not pair[1]:
        _port(slaves, ends[0] if not pair[0] else ends[1], where, problems)
        return None
    if len(pair[0]) != len(pair[1]):
        problems.append(
            f"{where}: {connection.source} has {len(pair[0])} element{'s' * (len(pair[0]) > 1)} but "
            f"{connection.target} has {len(pair[1])}"
        )
        return None
    return list(zip(*pair))
