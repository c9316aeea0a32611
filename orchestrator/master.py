"""A fixed-step co-simulation master for FMI 2.0 co-simulation FMUs, on fmpy's FMU2Slave.

It knows FMUs, ports and time, nothing of the physics. Per communication point t_n = start + n·h (n an integer, so
10⁶ steps do not drift):

- ``gauss-seidel``: the instances are visited in the order of the connection graph (or the order given); each one
  gets its inputs from its sources' current outputs, then its outputs are read. Feedthrough chains (arm → human →
  estimator → controller) therefore carry no delay. Inputs whose source comes later in the order (the loop back to a
  state-like FMU) are set again once every output is known. Then every FMU steps from t_n with those inputs.
- ``jacobi``: every output is read first, then every input is set, then every FMU steps: each feedthrough
  connection adds one step of delay, as in a parallel master.

Each FMI call is checked; a Discard, Error or Fatal, or a NaN or infinite value on a connection, stops the run with
the FMU's name, the time and the FMU's own logged message, and the records up to that point are kept.
"""

from __future__ import annotations

import array
import ctypes
import functools
import math
import re
import shutil
import sys
import time as clock
import zipfile
from collections import deque
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Callable
from xml.etree import ElementTree

import fmpy
import numpy as np
from fmpy import extract, read_model_description
from fmpy.fmi1 import FMICallException

from .traces import TraceStore
from fmpy.fmi2 import (
    FMU2Slave,
    fmi2CallbackAllocateMemoryTYPE,
    fmi2CallbackFreeMemoryTYPE,
    fmi2CallbackFunctions,
    fmi2CallbackLoggerTYPE,
    fmi2Real,
    fmi2ValueReference,
)

from . import limits
from .errors import InputError, quote
from .scenario import Connection, Signal, steps_between, suggest

STATUS = ["OK", "Warning", "Discard", "Error", "Fatal", "Pending"]

#: FMU file → its extraction, kept for the life of the process (sweep workers: extract once, reuse per task)
_EXTRACTIONS: dict[tuple[str, float], str] | None = None


def keep_extractions() -> None:
    """From now on this process extracts each FMU file once and reuses the folder; removed at exit."""
    global _EXTRACTIONS
    if _EXTRACTIONS is None:
        import atexit

        _EXTRACTIONS = {}
        atexit.register(lambda: [shutil.rmtree(d, ignore_errors=True) for d in _EXTRACTIONS.values()])


def extract_ahead(path: Path) -> None:
    """Extract the FMU now into the folders kept by :func:`keep_extractions`, for the runs to come."""
    if _EXTRACTIONS is None:
        raise RuntimeError("extract_ahead needs keep_extractions() first")
    _extract(path)


def _extract(path: Path) -> tuple[str, bool]:
    """An extraction folder for the FMU, and whether the run owns it (and must remove it)."""
    if _EXTRACTIONS is None:
        return extract(str(path)), True
    key = (str(Path(path).resolve()), Path(path).stat().st_mtime)
    if key not in _EXTRACTIONS:
        _EXTRACTIONS[key] = extract(str(path))
    return _EXTRACTIONS[key], False


class SetupError(InputError):
    """The system cannot be built: unknown variable, bad connection, bad parameter, unreadable FMU."""


class RunFault(RuntimeError):
    """A fault during the run: names the FMU instance, the simulation time and the cause."""

    def __init__(self, instance: str | None, time: float, cause: str) -> None:
        self.instance, self.time, self.cause = instance, time, cause
        where = f"FMU '{instance}' at t = {time:.6g} s" if instance else f"the run stopped at t = {time:.6g} s"
        super().__init__(f"{where}: {cause}")

    def __reduce__(self):  # results come back from worker processes
        return (RunFault, (self.instance, self.time, self.cause))


@dataclass
class RunResult:
    """Recorded signals at the communication points, and whether the run reached its stop time."""

    names: list[str]
    trace: TraceStore  # the rows (time, then the signals of ``names``), in a file or in memory
    complete: bool
    fault: RunFault | None = None
    wall_time: float = 0.0  # s, the whole run: instantiation, initialisation, stepping, clean-up
    steps: int = 0  # macro steps taken (fewer than planned when the run stopped early)
    stepping_time: float = 0.0  # s of wall time in the step loop alone (from the first exchange to the last step)
    stepping_cpu: float = 0.0  # s of CPU time of the thread that ran the step loop (the FMU calls run in it)

    @property
    def time(self) -> np.ndarray:
        return self.trace.column(0)

    @property
    def values(self) -> np.ndarray:
        """Every recorded signal, (rows, signals): the whole trace in memory (for short runs)."""
        columns = [self.trace.column(1 + j) for j in range(len(self.names))]
        return np.column_stack(columns) if columns else np.empty((self.trace.rows, 0))

    def column(self, name: str) -> np.ndarray:
        return self.trace.column(1 + self.names.index(name))


# ---------------------------------------------------------------------------------------------------------------
# FMU files
# ---------------------------------------------------------------------------------------------------------------


def communication_time(start: float, step: float, n: int) -> float:
    """t_n = start + n·h from the integer tick n: no error accumulates over the steps."""
    return start + n * step


#: (resolved path, size, mtime) → model description: a file read once per process (check, sweeps, the fuzz test)
_DESCRIPTIONS: dict[tuple[str, int, int], Any] = {}
#: ELF e_machine of the platforms fmpy runs here
_ELF_MACHINES = {"x86_64": 62, "aarch64": 183}


def read_fmu(path: Path, instance: str) -> Any:
    """The model description of a co-simulation FMI 2.0 FMU for this platform; :class:`SetupError` says why not.

    The archive is checked before anything is extracted: a zip, with a model description, no entry that would land
    outside its folder, and a binary for this platform that is a shared library this machine can load.
    """
    where = f"fmus.{instance}: {path}"
    path = Path(path)
    try:
        if path.is_dir():
            raise SetupError([f"{where}: is a folder, not an FMU file (give the .fmu archive)"])
        if not path.is_file():
            raise SetupError([f"{where}: FMU file not found"])
        info = path.stat()
    except OSError as error:
        raise SetupError([f"{where}: cannot read the FMU ({error.strerror or error})"]) from None
    key = (str(path.resolve()), info.st_size, info.st_mtime_ns)
    if key not in _DESCRIPTIONS:
        _DESCRIPTIONS[key] = _read_fmu(path, where)
    return _DESCRIPTIONS[key]


def _read_fmu(path: Path, where: str) -> Any:
    try:
        if not zipfile.is_zipfile(path):
            raise SetupError([f"{where}: not an FMU (not a zip archive)"])
        with zipfile.ZipFile(path) as archive:
            return _check_archive(archive, path, where)
    except (zipfile.BadZipFile, OSError, EOFError) as error:
        raise SetupError([f"{where}: not a readable FMU archive ({error})"]) from None


def _check_archive(archive: zipfile.ZipFile, path: Path, where: str) -> Any:
    names = archive.namelist()
    unsafe = [n for n in names if n.startswith("/") or ".." in Path(n).parts or ":" in n.split("/")[0]]
    if unsafe:
        raise SetupError([f"{where}: archive entry {quote(unsafe[0])} would extract outside its folder; refused"])
    if "modelDescription.xml" not in names:
        raise SetupError([f"{where}: not an FMU (no modelDescription.xml in the archive)"])
    try:
        version = ElementTree.fromstring(archive.read("modelDescription.xml")).get("fmiVersion")
    except ElementTree.ParseError as error:
        raise SetupError([f"{where}: invalid modelDescription.xml ({error})"]) from None
    if version != "2.0":
        raise SetupError([f"{where}: FMI {str(version)[:20]}; this master runs FMI 2.0 co-simulation FMUs"])
    try:
        md = read_model_description(str(path), validate=False)
    except Exception as error:  # fmpy raises plain exceptions for bad XML
        raise SetupError([f"{where}: invalid modelDescription.xml ({str(error).splitlines()[0][:120]})"]) from None
    if md.coSimulation is None:
        raise SetupError([f"{where}: no co-simulation interface (model exchange only)"])
    binary = f"binaries/{fmpy.platform}/{md.coSimulation.modelIdentifier}{fmpy.sharedLibraryExtension}"
    if binary not in names:
        raise SetupError([f"{where}: no binary for this platform ({binary} is missing)"])
    problem = _elf_problem(archive.open(binary).read(20))
    if problem:
        raise SetupError([f"{where}: {binary} {problem}"])
    return md


def _elf_problem(header: bytes) -> str | None:
    """Why a shared library cannot be loaded on this machine, from its ELF header; None when it can."""
    import platform
    import struct

    if sys.platform != "linux":
        return None
    if len(header) < 20 or header[:4] != b"\x7fELF":
        return "is not an ELF shared library"
    if header[4] != 2:
        return "is a 32-bit library; this machine runs 64-bit ones"
    if header[5] != 1:
        return "is a big-endian library; this machine is little-endian"
    e_type, e_machine = struct.unpack("<HH", header[16:20])
    if e_type != 3:
        return "is an ELF file but not a shared library"
    expected = _ELF_MACHINES.get(platform.machine())
    if expected is not None and e_machine != expected:
        return f"is built for another processor (ELF machine {e_machine}, this machine needs {expected})"
    return None


@dataclass
class _Port:
    name: str
    vr: int
    type: str
    causality: str
    variability: str
    minimum: float | None = None  # the model description's min and max (FMI: inclusive), None when not declared
    maximum: float | None = None


class Instance:
    """One FMU instance: its ports, its fmpy slave, preallocated buffers for its connected inputs and outputs."""

    def __init__(self, name: str, path: Path, md: Any) -> None:
        self.name, self.path, self.md = name, Path(path), md
        self.ports = {v.name: _Port(v.name, v.valueReference, v.type, v.causality, v.variability,
                                    _bound(v.min), _bound(v.max)) for v in md.modelVariables}  # fmt: skip
        self.feedthrough_inputs = self._feedthrough_inputs(md)
        self.slave: FMU2Slave | None = None
        self.directory: str | None = None
        self.owns_directory = True
        self.messages: deque[str] = deque(maxlen=20)
        self.failed = False  # a call returned Error or Fatal: the standard allows no fmi2Terminate then
        self.inputs: list[str] = []  # connected inputs, in buffer order
        self.outputs: list[str] = []  # outputs read each step, in buffer order

    @staticmethod
    def _feedthrough_inputs(md: Any) -> set[str]:
        """Inputs on which some output depends (FMI: no 'dependencies' attribute means every input)."""
        inputs = {v.name for v in md.modelVariables if v.causality == "input"}
        used: set[str] = set()
        for unknown in md.outputs:
            if unknown.dependencies is None:
                return inputs
            used.update(d.name for d in unknown.dependencies if d.name in inputs)
        return used

    def allocate(self) -> None:
        n_in, n_out = len(self.inputs), len(self.outputs)
        self.in_vr = (fmi2ValueReference * n_in)(*[self.ports[n].vr for n in self.inputs])
        # the values in array.array buffers, which Python reads, writes and sums several times faster than ctypes
        # arrays (a sum: 0.15 µs against 0.77), and ctypes views of the same memory for the FMI calls
        self.in_values = array.array("d", bytes(8 * n_in))
        self.in_c = (fmi2Real * n_in).from_buffer(self.in_values)
        self.out_vr = (fmi2ValueReference * n_out)(*[self.ports[n].vr for n in self.outputs])
        self.out_values = array.array("d", bytes(8 * n_out))
        self.out_c = (fmi2Real * n_out).from_buffer(self.out_values)

    def last_message(self) -> str:
        return self.messages[-1] if self.messages else "the FMU logged no message"


# ---------------------------------------------------------------------------------------------------------------
# the master
# ---------------------------------------------------------------------------------------------------------------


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


class Master:
    """Builds the system (checks first, then instantiates) and runs it."""

    def __init__(self, system: System) -> None:
        self.system = system
        problems: list[str] = []
        self.instances: dict[str, Instance] = {}
        for name, path in system.fmus.items():
            try:
                self.instances[name] = Instance(name, path, read_fmu(path, name))
            except SetupError as error:
                problems += error.problems
        if problems:
            raise SetupError(problems)
        problems += self._check_interfaces()
        if problems:
            raise SetupError(problems)
        problems += self._check_connections()
        problems += self._check_parameters()
        problems += self._check_record()
        if problems:
            raise SetupError(problems)
        self.order = list(system.order) if system.order else self._graph_order()
        self.unconnected_inputs = [f"{i.name}.{p.name}" for i in self.instances.values() for p in i.ports.values()
                                   if p.causality == "input" and p.name not in i.inputs]  # fmt: skip
        self.steps = steps_between(system.start, system.stop, system.step)

    # -- checks ---------------------------------------------------------------------------------------------------

    def _port(self, signal: Signal, where: str, problems: list[str]) -> _Port | None:
        instance = self.instances.get(signal.instance)
        if instance is None:
            problems.append(f"{where}: no FMU instance '{signal.instance}'{suggest(signal.instance, list(self.instances))}")
            return None
        port = instance.ports.get(signal.variable)
        if port is None:
            problems.append(f"{where}: FMU '{signal.instance}' has no variable '{signal.variable}'"
                            f"{suggest(signal.variable, list(instance.ports))}")  # fmt: skip
        return port

    def _check_interfaces(self) -> list[str]:
        problems = []
        for name, reference in self.system.interfaces.items():
            instance = self.instances[name]
            differences = port_differences(read_fmu(reference, name), instance.md)
            if differences:
                problems.append(f"fmus.{name}: {instance.path.name} cannot replace {Path(reference).name}: "
                                + "; ".join(differences))  # fmt: skip
        return problems

    def _check_connections(self) -> list[str]:
        problems: list[str] = []
        sources: dict[tuple[str, str], str] = {}
        for index, connection in enumerate(self.system.connections):
            where = f"connections[{index + 1}] '{connection.text}'"
            source = self._port(connection.source, where, problems)
            target = self._port(connection.target, where, problems)
            if source is None or target is None:
                continue
            if source.causality != "output":
                problems.append(f"{where}: {connection.source} is {_a(source.causality)}, not an output")
            if target.causality != "input":
                problems.append(f"{where}: {connection.target} is {_a(target.causality)}, not an input")
            if source.type != target.type:
                problems.append(f"{where}: {connection.source} is {source.type} but {connection.target} is {target.type}")
            elif source.type != "Real":
                problems.append(f"{where}: only Real connections are supported, {connection.source} is {source.type}")
            key = (connection.target.instance, connection.target.variable)
            if key in sources:
                problems.append(f"{where}: {connection.target} already has a source ({sources[key]})")
            sources[key] = connection.text
            if not problems:
                self.instances[key[0]].inputs.append(key[1])
                src = self.instances[connection.source.instance]
                if connection.source.variable not in src.outputs:
                    src.outputs.append(connection.source.variable)
        return problems

    def _check_parameters(self) -> list[str]:
        problems: list[str] = []
        self._start_values: dict[str, list[tuple[_Port, Any]]] = {}
        for name, values in self.system.parameters.items():
            instance = self.instances.get(name)
            if instance is None:
                problems.append(f"parameters.{name}: no FMU instance '{name}'{suggest(name, list(self.instances))}")
                continue
            assignments: list[tuple[_Port, Any]] = []
            for variable, value in values.items():
                where = f"parameters of '{name}': {variable}"
                expanded = _expand(variable, value, instance.ports)
                if expanded is None:
                    problems.append(f"{where}: FMU '{name}' has no parameter '{variable}'"
                                    f"{suggest(variable, [p for p in instance.ports])}")  # fmt: skip
                    continue
                for element, element_value in expanded:
                    port = instance.ports[element]
                    if port.causality not in ("parameter", "input") or port.variability == "constant":
                        problems.append(f"{where}: '{element}' is {_a(port.causality)}, it cannot be set")
                        continue
                    converted = _convert(element_value, port.type)
                    if converted is None:
                        problems.append(f"{where}: '{element}' is {port.type}, not {type(element_value).__name__} "
                                        f"{quote(element_value)}")  # fmt: skip
                        continue
                    if port.type == "Real" and not math.isfinite(converted):  # the FMUs refuse it (FMI contract)
                        problems.append(f"{where}: '{element}' must be a finite number, not {quote(converted)}")
                        continue
                    if port.type in ("Real", "Integer") and not _within(converted, port.minimum, port.maximum):
                        problems.append(f"{where}: '{element}' must be {_range_text(port)} (the FMU's declared "
                                        f"range), not {quote(converted)}")  # fmt: skip
                        continue
                    low, high = limits.FMI_INTEGER
                    if port.type == "Integer" and not low <= converted <= high:
                        problems.append(f"{where}: '{element}' is an FMI Integer, from {low} to {high}, not "
                                        f"{quote(converted)}")  # fmt: skip
                        continue
                    assignments.append((port, converted))
            self._start_values[name] = assignments
        return problems

    def _check_record(self) -> list[str]:
        problems: list[str] = []
        for index, signal in enumerate(self.system.record):
            port = self._port(signal, f"record[{index + 1}] '{signal}'", problems)
            if port is None:
                continue
            if port.type != "Real":
                problems.append(f"record[{index + 1}]: {signal} is {port.type}; only Real signals are recorded")
            elif port.causality == "output":
                outputs = self.instances[signal.instance].outputs
                if signal.variable not in outputs:
                    outputs.append(signal.variable)
            elif port.causality != "input" or signal.variable not in self.instances[signal.instance].inputs:
                problems.append(f"record[{index + 1}]: {signal} is neither an output nor a connected input")
        return problems

    def _graph_order(self) -> list[str]:
        """Topological order of the feedthrough graph; ties keep the order of the fmus section."""
        names = list(self.instances)
        depends: dict[str, set[str]] = {n: set() for n in names}
        for connection in self.system.connections:
            target = self.instances[connection.target.instance]
            if connection.target.variable in target.feedthrough_inputs:
                depends[target.name].add(connection.source.instance)
        order: list[str] = []
        while len(order) < len(names):
            ready = [n for n in names if n not in order and depends[n] <= set(order)]
            if not ready:
                loop = [n for n in names if n not in order]
                raise SetupError([f"algebraic loop through {', '.join(loop)}: every one has a feedthrough input fed "
                                  f"by another; give 'order' to break it (with one step of delay)"])  # fmt: skip
            order.append(ready[0])
        return order

    def start_values(self) -> dict[str, dict[str, Any]]:
        """The checked parameter values per instance, vectors expanded to the FMU's own names."""
        return {name: {port.name: value for port, value in self._start_values.get(name, [])} for name in self.instances}

    # -- running --------------------------------------------------------------------------------------------------

    def run(self, progress: Callable[[int], None] | None = None, should_stop: Callable[[], str | None] | None = None
            ) -> RunResult:  # fmt: skip
        """Instantiate, initialise, step to the stop time; always free the instances and their folders.

        ``should_stop`` is asked after every step; a reason it returns ends the run there, the records kept.
        """
        system = self.system
        names = [str(s) for s in system.record]
        trace = TraceStore(1 + len(names), system.trace_path)
        add_row = trace.add
        routes = self._routes()
        started = clock.perf_counter()
        loop_started = loop_cpu = None
        stepping = (0.0, 0.0)
        fault: RunFault | None = None
        now = system.start
        taken = 0  # steps done: the planned count only for a run that reaches its stop time
        try:
            exchange = self._instantiate(routes)
            recorded = self._recorded_buffers()
            every, h, start, last = system.record_every, system.step, system.start, self.steps
            resample = system.record_after_inputs and system.algorithm == "jacobi"
            steppers = [(self.instances[name], self.instances[name].do_step,
                         self.instances[name].slave.component) for name in self.order]  # fmt: skip
            loop_started, loop_cpu = clock.perf_counter(), clock.thread_time()
            for n in range(last + 1):
                taken = n
                now = communication_time(start, h, n)
                exchange(now)
                if resample:
                    for instance, _, _ in routes:
                        self._get(instance, now)
                # asked once per step; a stop keeps the point reached, recorded whatever record_every says
                reason = should_stop() if should_stop is not None else None
                if n % every == 0 or n == last or reason:
                    add_row([now] + [buffer[k] for buffer, k in recorded])
                if reason:
                    raise RunFault(None, now, reason)
                if n == last:
                    break
                for instance, do_step, component in steppers:
                    status = do_step(component, now, h, 1)
                    if status > WARNING:
                        raise self._fault(instance, now, "fmi2DoStep", FMICallException("fmi2DoStep", status))
                if progress is not None and n % 1000 == 0:
                    progress(n)
        except RunFault as error:
            fault = error
        finally:
            if loop_started is not None:
                stepping = (clock.perf_counter() - loop_started, clock.thread_time() - loop_cpu)
            self._free()
            trace.close()
        return RunResult(names, trace, fault is None, fault, clock.perf_counter() - started, taken,
                         *stepping)  # fmt: skip

    def _routes(self) -> list[tuple[Instance, list[tuple[int, Any, int]], list[tuple[int, Any, int]]]]:
        """Per instance in order: its (input index ← source buffer, index) copies, split into forward and back."""
        position = {name: i for i, name in enumerate(self.order)}
        routes = []
        for name in self.order:
            instance = self.instances[name]
            forward, back = [], []
            for connection in self.system.connections:
                if connection.target.instance != name:
                    continue
                source = self.instances[connection.source.instance]
                entry = (instance.inputs.index(connection.target.variable), source,
                         source.outputs.index(connection.source.variable))  # fmt: skip
                later = position[source.name] >= position[name]
                (back if later and self.system.algorithm == "gauss-seidel" else forward).append(entry)
            routes.append((instance, forward, back))
        return routes

    def _jacobi_exchange(self, routes: list, now: float) -> None:
        """Jacobi: every output read, then every input set (each feedthrough connection a step late)."""
        for instance, _, _ in routes:
            self._get(instance, now)
        for instance, forward, _ in routes:
            self._set(instance, forward, now)

    def _sweep(self, routes: list) -> Callable[[float], None]:
        """Gauss-Seidel: in the master's order each FMU's inputs set, then its outputs read; then the inputs whose
        source comes later set again. One flat loop over prebuilt tuples, without a method call per FMU and per
        direction (the master's own cost is what this saves)."""
        plan = []
        for instance, forward, _ in routes:
            copies = [(index, source.out_values, k) for index, source, k in forward]
            plan.append((instance, instance.set_inputs, instance.in_values, copies, instance.get_outputs,
                         instance.out_values, len(instance.out_values)))  # fmt: skip
        back = [(instance, instance.set_inputs, instance.in_values,
                 [(index, source.out_values, k) for index, source, k in copies])
                for instance, _, copies in routes if copies]  # fmt: skip
        isfinite = math.isfinite

        def sweep(now: float) -> None:
            instance, call = None, "fmi2SetReal"
            try:
                for instance, set_inputs, in_values, copies, get_outputs, out_values, n_out in plan:
                    if copies:
                        for index, buffer, k in copies:
                            in_values[index] = buffer[k]
                        call = "fmi2SetReal"
                        status = set_inputs()
                        if status > WARNING:
                            raise FMICallException(call, status)
                    if n_out:
                        call = "fmi2GetReal"
                        status = get_outputs()
                        if status > WARNING:
                            raise FMICallException(call, status)
                        if not isfinite(sum(out_values)):
                            self._not_finite(instance, now)
                call = "fmi2SetReal"
                for instance, set_inputs, in_values, copies in back:
                    for index, buffer, k in copies:
                        in_values[index] = buffer[k]
                    status = set_inputs()
                    if status > WARNING:
                        raise FMICallException(call, status)
            except FMICallException as error:
                raise self._fault(instance, now, call, error) from None

        return sweep

    def _set(self, instance: Instance, copies: list, now: float) -> None:
        if not copies:
            return
        values = instance.in_values
        for index, source, source_index in copies:
            values[index] = source.out_values[source_index]
        status = instance.set_inputs()
        if status > WARNING:
            raise self._fault(instance, now, "fmi2SetReal", FMICallException("fmi2SetReal", status))

    def _get(self, instance: Instance, now: float) -> None:
        values = instance.out_values
        if not len(values):
            return
        status = instance.get_outputs()
        if status > WARNING:
            raise self._fault(instance, now, "fmi2GetReal", FMICallException("fmi2GetReal", status))
        if not math.isfinite(sum(values)):
            self._not_finite(instance, now)

    @staticmethod
    def _not_finite(instance: Instance, now: float) -> None:
        """Raise the fault naming the first output of the instance's buffer that is NaN or infinite."""
        values = instance.out_values
        bad = next(n for n, v in zip(instance.outputs, values) if not math.isfinite(v))
        raise RunFault(instance.name, now, f"output {bad} is {values[instance.outputs.index(bad)]} "
                                           f"({instance.last_message()})")  # fmt: skip

    def _call(self, instance: Instance, now: float, function: str, *args: Any) -> Any:
        try:
            return getattr(instance.slave, function)(*args)
        except FMICallException as error:
            raise self._fault(instance, now, function, error) from None

    @staticmethod
    def _fault(instance: Instance, now: float, function: str, error: FMICallException) -> RunFault:
        instance.failed = error.status >= 3
        status = STATUS[error.status] if 0 <= error.status < len(STATUS) else str(error.status)
        call = function.removeprefix("fmi2")
        call = call[0].lower() + call[1:]  # fmi2DoStep → doStep, as FMI users name the calls
        return RunFault(instance.name, now, f"{call} returned {status}: {instance.last_message()}")

    def _recorded_buffers(self) -> list[tuple[Any, int]]:
        """Where each recorded signal is read from: an instance's output or input buffer, and the index in it."""
        buffers = []
        for signal in self.system.record:
            instance = self.instances[signal.instance]
            if signal.variable in instance.outputs:
                buffers.append((instance.out_values, instance.outputs.index(signal.variable)))
            else:
                buffers.append((instance.in_values, instance.inputs.index(signal.variable)))
        return buffers

    def _instantiate(self, routes: list) -> Callable[[float], None]:
        """Instantiate and initialise every FMU, the values propagated along the connections before the first step;
        return the exchange of values at a communication point that the run then repeats."""
        system = self.system
        for name in self.order:
            instance = self.instances[name]
            instance.allocate()
            instance.failed = False
            instance.directory, instance.owns_directory = _extract(instance.path)
            instance.slave = FMU2Slave(guid=instance.md.guid, unzipDirectory=instance.directory,
                                       modelIdentifier=instance.md.coSimulation.modelIdentifier,
                                       instanceName=name)  # fmt: skip
            instance.callbacks = _callbacks(instance, system.echo_log)
            try:
                instance.slave.instantiate(callbacks=instance.callbacks, loggingOn=True)
            except Exception as error:
                instance.slave = None
                raise RunFault(name, system.start, f"fmi2Instantiate failed ({error}): {instance.last_message()}")
            instance.do_step = _raw_function(instance.slave, "fmi2DoStep")
            instance.set_inputs = _bound_call(instance.slave, "fmi2SetReal", instance.in_vr, instance.in_c)
            instance.get_outputs = _bound_call(instance.slave, "fmi2GetReal", instance.out_vr, instance.out_c)
            self._call(instance, system.start, "setupExperiment", None, system.start, system.stop)
            self._call(instance, system.start, "enterInitializationMode")
            for port, value in self._start_values.get(name, []):
                setter = {"Real": "setReal", "Integer": "setInteger", "Boolean": "setBoolean", "String": "setString"}
                self._call(instance, system.start, setter[port.type], [port.vr], [value])
        if system.algorithm == "gauss-seidel":
            exchange = self._sweep(routes)
        else:
            exchange = lambda now: self._jacobi_exchange(routes, now)  # noqa: E731
        exchange(system.start)  # in initialisation mode, in the master's order
        for name in self.order:
            self._call(self.instances[name], system.start, "exitInitializationMode")
        return exchange

    def _free(self) -> None:
        for instance in self.instances.values():
            if instance.slave is not None:
                try:
                    if not instance.failed:
                        instance.slave.terminate()
                except Exception:
                    pass  # an instance in 'step failed' may refuse too; it is freed all the same
                try:
                    instance.slave.freeInstance()
                except Exception:
                    pass
                instance.slave = None
            if instance.directory:
                if instance.owns_directory:
                    shutil.rmtree(instance.directory, ignore_errors=True)
                instance.directory = None


def port_differences(reference: Any, candidate: Any) -> list[str]:
    """What ``candidate`` lacks to stand in for ``reference`` (its inputs and outputs by name, causality and type),
    one entry per kind of difference, each naming its ports: 'missing outputs f_axis, x_Hd'."""
    offered = {v.name: v for v in candidate.modelVariables}
    groups: dict[str, list[str]] = {}
    for port in reference.modelVariables:
        if port.causality not in ("input", "output"):
            continue
        other = offered.get(port.name)
        if other is None:
            groups.setdefault(f"missing {port.causality}s", []).append(port.name)
        elif other.causality != port.causality:
            groups.setdefault(f"{other.causality}s, not {port.causality}s", []).append(port.name)
        elif other.type != port.type:
            groups.setdefault(f"{other.type}, not {port.type}", []).append(port.name)
    return [f"{kind} {', '.join(names[:3])}{f' and {len(names) - 3} more' if len(names) > 3 else ''}"
            for kind, names in sorted(groups.items(), key=lambda item: not item[0].startswith("missing"))]


def _a(word: str) -> str:
    return f"an {word}" if word[0] in "aeiou" else f"a {word}"


#: fmi2Warning: a status above it is a failure (fmpy's rule)
WARNING = 1


def _bound_call(slave: FMU2Slave, name: str, references: Any, values: Any) -> Callable[[], int]:
    """fmi2SetReal or fmi2GetReal of the slave on fixed buffers, as a call without arguments returning the status.

    Every argument is a ctypes object made once and the function has no ``argtypes``: ctypes then passes them as
    they are, where with argtypes it checks and converts each pointer on every call (0.4 µs a call, an eighth of
    the cost of a cheap FMI call from Python)."""
    dll = _library(slave, name)
    if dll is not None:
        function = getattr(dll, name)
        function.argtypes, function.restype = None, ctypes.c_int
    else:
        function = _raw_function(slave, name)  # fmpy's wrapper, which converts the ctypes objects itself
    return functools.partial(function, ctypes.c_void_p(slave.component), references,
                             ctypes.c_size_t(len(values)), values)  # fmt: skip


def _raw_function(slave: FMU2Slave, name: str) -> Callable[..., int]:
    """The FMU's own function, returning its status, without fmpy's Python wrapper per call (which checks the status
    and logs; the master checks the status itself). fmpy's wrapper where its table is absent."""
    dll = _library(slave, name)
    if dll is not None:
        wrapped = slave._functions[name]
        function = getattr(dll, name)
        function.argtypes, function.restype = wrapped.argtypes, wrapped.restype
        return function
    wrapped = getattr(slave, name)

    def checked(*args: Any) -> int:
        try:
            wrapped(*args)
        except FMICallException as error:
            return error.status
        return 0

    return checked


#: what marks an FMU whose model runs Python in this process: this project's loader, or pythonfmu's own binary
_PYTHON_FMU_MARKERS = ("phri_fmu.cfg", "slavemodule.txt")


def _library(slave: FMU2Slave, name: str) -> ctypes.CDLL | None:
    """A fresh handle on the FMU's loaded library for calling ``name`` directly (None where fmpy's table lacks it).

    For an FMU that runs Python, ctypes.PyDLL: it keeps the GIL over the call, where CDLL lets go of it and the FMU's
    Python takes it straight back, two hand-overs per FMI call, slower still in a process with other threads (a Dask
    worker). Any other FMU gets CDLL, which releases the GIL as ctypes always does: such an FMU may run threads that
    call back into Python (the logger), and holding the GIL there could deadlock them."""
    functions, dll = getattr(slave, "_functions", None), getattr(slave, "dll", None)
    if not (isinstance(functions, dict) and name in functions and dll is not None):
        return None
    resources = Path(getattr(slave, "unzipDirectory", "") or ".") / "resources"
    runs_python = any((resources / marker).is_file() for marker in _PYTHON_FMU_MARKERS)
    return (ctypes.PyDLL if runs_python else ctypes.CDLL)(None, handle=dll._handle)


def _bound(value: Any) -> float | None:
    """A min or max attribute of the model description as a number (None when absent or not a number)."""
    try:
        bound = float(value)
    except (TypeError, ValueError):
        return None
    return bound if math.isfinite(bound) else None


def _within(value: float, minimum: float | None, maximum: float | None) -> bool:
    return (minimum is None or value >= minimum) and (maximum is None or value <= maximum)


def _range_text(port: _Port) -> str:
    if port.maximum is None:
        return f"at least {port.minimum:g}"
    if port.minimum is None:
        return f"at most {port.maximum:g}"
    return f"from {port.minimum:g} to {port.maximum:g}"


def _expand(variable: str, value: Any, ports: dict[str, _Port]) -> list[tuple[str, Any]] | None:
    """A list value for ``name`` sets ``name[1]`` … ``name[n]``; None when the FMU has no such variable."""
    if variable in ports:
        return [(variable, value)]
    if isinstance(value, list):
        elements = [f"{variable}[{i + 1}]" for i in range(len(value))]
        if all(e in ports for e in elements) and f"{variable}[{len(value) + 1}]" not in ports:
            return list(zip(elements, value))
    return None


def _convert(value: Any, kind: str) -> Any:
    if kind == "Real" and isinstance(value, (int, float)) and not isinstance(value, bool):
        return float(value)
    if kind == "Integer" and isinstance(value, int) and not isinstance(value, bool):
        return value
    if kind == "Integer" and isinstance(value, float) and math.isfinite(value) and value.is_integer():
        return int(value)
    if kind == "Boolean" and isinstance(value, bool):
        return value
    if kind == "String" and isinstance(value, str) and "\0" not in value:
        return value
    return None


def _unescaped(message: str) -> str:
    """An FMI 2.0 logger message as text: it is a printf format ('%%' is '%') in which '##' is '#' (a lone '#'
    opens a #r17# variable reference, left as it is)."""
    return re.sub(r"%%|##", lambda pair: pair.group()[0], message)


def _callbacks(instance: Instance, echo: bool = False) -> fmi2CallbackFunctions:
    """FMI callbacks whose logger keeps the instance's last messages (shown when the instance fails), and with
    ``echo`` prints every message."""

    def log(component, name, status, category, message) -> None:
        text = _unescaped(message.decode("utf-8", "replace")) if message else ""
        if echo:
            kind = STATUS[status] if 0 <= status < len(STATUS) else str(status)
            print(f"[{instance.name}] {kind}: {text.strip()}", file=sys.stderr, flush=True)
        if status >= 2:  # Discard, Error, Fatal: keep what the FMU said
            instance.messages.append(text.strip().splitlines()[0] if text.strip() else STATUS[status])

    callbacks = fmi2CallbackFunctions()
    callbacks.logger = fmi2CallbackLoggerTYPE(log)
    callbacks.allocateMemory = fmi2CallbackAllocateMemoryTYPE(fmpy.calloc)  # fmpy's own, as its defaults use
    callbacks.freeMemory = fmi2CallbackFreeMemoryTYPE(fmpy.free)
    return callbacks
