"""One FMU instance behind the one small interface the algorithms use, whatever FMI interface it runs through.

A :class:`Slave` holds the instance's ports and, per FMI base type, a :class:`Channel` of the inputs the system sets
and one of the outputs it reads: a value buffer and the FMI call bound to it (``fmi2SetReal`` on the Real inputs'
buffer, and so on). The algorithms copy values between buffers and call the channels; ``do_step`` advances the
instance one communication step. :class:`CoSimulationSlave` is an FMU's own ``fmi2DoStep``; the Model Exchange
slave (:mod:`orchestrator.core.fmi.model_exchange`) integrates between communication points behind the same interface.

The Real channel's buffer and calls are also the attributes ``in_values``, ``out_values``, ``set_inputs`` and
``get_outputs``: the paper's system is Real only, and its exchange reads them directly.
"""

from __future__ import annotations

import array
import ctypes
import functools
import math
import shutil
from collections import deque
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Callable

from fmpy.fmi1 import FMICallException
from fmpy.fmi2 import FMU2Slave, fmi2ValueReference

from orchestrator.core.fmi import pythonfmu_state
from orchestrator.core.fmi.archive import extraction
from orchestrator.core.fmi.log import STATUS, callbacks2
from orchestrator.errors import RunFault

#: fmi2Warning: a status above it is a failure (fmpy's rule)
WARNING = 1
#: newDiscreteStates calls of one event iteration (a Model Exchange FMU's, or the master's over a loop) before it
#: counts as not converging
MAX_EVENT_ITERATIONS = 1000
#: the FMI base types in the order their channels are called; an Enumeration travels as an Integer
KINDS = ("Real", "Integer", "Boolean", "String")
BASE_TYPE = {"Real": "Real", "Integer": "Integer", "Enumeration": "Integer", "Boolean": "Boolean", "String": "String"}
#: the buffer of each base type: doubles, and C ints for fmi2Integer and fmi2Boolean (a list of str for String)
_TYPECODE = {"Real": "d", "Integer": "i", "Boolean": "i"}
_C_TYPE = {"Real": ctypes.c_double, "Integer": ctypes.c_int, "Boolean": ctypes.c_int}


@dataclass
class Port:
    """A variable of the model description, as the master needs it."""

    name: str
    vr: int
    type: str  # Real, Integer, Enumeration, Boolean or String
    causality: str
    variability: str
    minimum: float | None = None  # the model description's min and max (FMI: inclusive), None when not declared
    maximum: float | None = None
    declared_type: str | None = None  # an Enumeration's type name
    items: dict[int, str] = field(default_factory=dict)  # an Enumeration's values and their item names
    # FMI 3.0 (orchestrator.core.fmi.cosim3): the variable's own type (Float32, Int8, ...), and an array element's place in it
    fmi_type: str | None = None
    element: int = 0  # the element's index in the variable's values (0 for a scalar)
    size: int = 1  # the variable's number of values
    array: str | None = None  # the array's name, for an element
    unit: str | None = None  # its unit, or its declared type's (FMI: a variable without one has its type's)


@dataclass
class Channel:
    """The connected inputs (or the read outputs) of one base type of one instance, in buffer order."""

    kind: str
    names: list[str]
    values: Any  # array.array of the kind's C type, or a list of str
    call: Callable[[], int]  # fmi2Set<kind> or fmi2Get<kind> on the buffer; returns the FMI status
    function: str  # the FMI function, for a fault's message
    part: int = 0  # the visit of the instance it belongs to, when an exchange visits it more than once


class Slave:
    """One FMU instance: its ports, the FMI instance, its channels; :meth:`call` and ``do_step`` report faults with
    the instance's name, the time and the FMU's own last message."""

    interface = "co-simulation"
    instantiate_function = "fmi2Instantiate"

    def __init__(self, name: str, path: Path, md: Any) -> None:
        self.name, self.path, self.md = name, Path(path), md
        self.ports = {v.name: _port(v) for v in md.modelVariables}
        self.feedthrough_inputs = _feedthrough_inputs(md)
        self.fmu: Any = None
        self.directory: str | None = None
        self.owns_directory = True
        self.messages: deque[str] = deque(maxlen=20)
        self.failed = False  # a call returned Error or Fatal: the standard allows no fmi2Terminate then
        self.inputs: dict[str, list[str]] = {kind: [] for kind in KINDS}  # connected inputs per base type
        self.outputs: dict[str, list[str]] = {kind: [] for kind in KINDS}  # outputs read each step per base type
        self.input_channels: list[Channel] = []
        self.output_channels: list[Channel] = []
        # the inputs set and the outputs read in each visit of an exchange ordered output by output (one channel
        # per part and type; orchestrator.core.schedule); empty: one part, all of them
        self.input_parts: list[list[str]] = []
        self.output_parts: list[list[str]] = []
        # recorded variables that are neither outputs nor connected inputs (locals, parameters, calculated
        # parameters, unconnected inputs, aliases): read per base type only when a row is recorded
        self.probes: dict[str, list[str]] = {kind: [] for kind in KINDS}
        self.probe_channels: list[Channel] = []
        self.start_values: list[tuple[Port, Any]] = []  # checked parameters and start values, set in initialisation

    @property
    def model_identifier(self) -> str:
        return self.md.coSimulation.modelIdentifier

    # -- setup --------------------------------------------------------------------------------------------------

    def instantiate(self, start: float, stop: float, echo_log: bool) -> None:
        """Extract, load, instantiate, set up the experiment and enter initialisation mode; bind the channels."""
        self.failed = False
        self.directory, self.owns_directory = extraction(self.path)
        try:
            self.fmu = self._load()
        except Exception as error:  # fmpy: the library does not load, or lacks an FMI function
            raise RunFault(self.name, start, f"the FMU's binary cannot be used here: "
                                             f"{str(error).splitlines()[0][:200]}") from None  # fmt: skip
        try:
            with pythonfmu_state.instantiating(self.fmu):
                self._instantiate(echo_log)
        except Exception as error:
            self.fmu = None
            raise RunFault(self.name, start, f"{self.instantiate_function} failed ({error}): "
                                             f"{self.last_message()}") from None  # fmt: skip
        self._bind()
        self._enter_initialization(start, stop)

    def _instantiate(self, echo_log: bool) -> None:
        self.callbacks = callbacks2(self, echo_log)
        self.fmu.instantiate(callbacks=self.callbacks, loggingOn=True)

    def _enter_initialization(self, start: float, stop: float) -> None:
        self.call(start, "setupExperiment", None, start, stop)
        self.call(start, "enterInitializationMode")

    def _load(self) -> Any:
        return FMU2Slave(guid=self.md.guid, unzipDirectory=self.directory, modelIdentifier=self.model_identifier,
                         instanceName=self.name)  # fmt: skip

    def _bind(self) -> None:
        self.input_channels = self._channels(self.inputs, self.input_parts, "Set")
        self.output_channels = self._channels(self.outputs, self.output_parts, "Get")
        self.probe_channels = self._channels(self.probes, [], "Get")
        real_in = next((c for c in self.input_channels if c.kind == "Real"), None)
        real_out = next((c for c in self.output_channels if c.kind == "Real"), None)
        self.in_values = real_in.values if real_in else array.array("d")
        self.out_values = real_out.values if real_out else array.array("d")
        self.set_inputs = real_in.call if real_in else None
        self.get_outputs = real_out.call if real_out else None
        self.do_step = self._stepper()

    def _stepper(self) -> Callable[[Any, float, float, int], int]:
        """``do_step(component, t, h, noSetFMUStatePriorToCurrentPoint)``, returning the FMI status."""
        raise NotImplementedError

    def _channels(self, ports: dict[str, list[str]], parts: list[list[str]], direction: str) -> list[Channel]:
        """A channel per base type (and per part, when the exchange visits the instance more than once)."""
        if not parts:
            return [self._channel(kind, ports[kind], direction) for kind in KINDS if ports[kind]]
        channels = []
        for number, part in enumerate(parts):
            for kind in KINDS:
                names = [name for name in ports[kind] if name in part]
                if names:
                    channels.append(self._channel(kind, names, direction))
                    channels[-1].part = number
        return channels

    def _channel(self, kind: str, names: list[str], direction: str) -> Channel:
        function = f"fmi2{direction}{kind}"
        references = (fmi2ValueReference * len(names))(*[self.ports[n].vr for n in names])
        if kind == "String":
            call, values = _string_call(self.fmu, function, references)
            return Channel(kind, names, values, call, function)
        values = array.array(_TYPECODE[kind], bytes(array.array(_TYPECODE[kind]).itemsize * len(names)))
        # array.array buffers, which Python reads, writes and sums several times faster than ctypes arrays (a sum:
        # 0.15 µs against 0.77), and ctypes views of the same memory for the FMI calls
        view = (_C_TYPE[kind] * len(names)).from_buffer(values)
        call = _bound_call(self.fmu, function, references, view)
        if kind == "Boolean" and direction == "Get":
            call = _as_booleans(call, values)
        return Channel(kind, names, values, call, function)

    def set_start(self, port: Port, value: Any, now: float) -> None:
        """A parameter's or an input's start value, in initialisation mode."""
        setter = {"Real": "setReal", "Integer": "setInteger", "Enumeration": "setInteger", "Boolean": "setBoolean",
                  "String": "setString"}[port.type]  # fmt: skip
        self.call(now, setter, [port.vr], [value])

    def exit_initialization(self, now: float) -> None:
        self.call(now, "exitInitializationMode")

    def start_of(self, name: str) -> Any:
        """An input's value before the exchange sets it: the scenario's start value, else the model description's,
        else zero (false, empty), as its channel's buffer holds it (a Boolean 0 or 1)."""
        given = [value for port, value in self.start_values if port.name == name]
        if given:
            return int(given[-1]) if self.ports[name].type == "Boolean" else given[-1]
        declared = next((v.start for v in self.md.modelVariables if v.name == name), None)
        return _start_value(self.ports[name].type, declared)

    # -- the values ---------------------------------------------------------------------------------------------

    def output_slot(self, variable: str) -> tuple[Any, int]:
        """The buffer an output is read into and its index there."""
        channel = next(c for c in self.output_channels if variable in c.names)
        return channel.values, channel.names.index(variable)

    def input_slot(self, variable: str) -> tuple[Any, int]:
        """The buffer a connected input is set from and its index there."""
        channel = next(c for c in self.input_channels if variable in c.names)
        return channel.values, channel.names.index(variable)

    def probe_slot(self, variable: str) -> tuple[Any, int]:
        """The buffer a recorded variable that is no output nor connected input is read into, and its index."""
        channel = next(c for c in self.probe_channels if variable in c.names)
        return channel.values, channel.names.index(variable)

    # -- faults -------------------------------------------------------------------------------------------------

    def call(self, now: float, function: str, *args: Any) -> Any:
        """fmpy's method ``function`` of the instance; a failure becomes a :class:`RunFault`."""
        try:
            return getattr(self.fmu, function)(*args)
        except FMICallException as error:
            raise self.fault(now, function, error.status) from None

    def fault(self, now: float, function: str, status: int) -> RunFault:
        self.failed = status >= 3
        text = STATUS[status] if 0 <= status < len(STATUS) else str(status)
        call = function.removeprefix("fmi2").removeprefix("fmi3")
        call = call[0].lower() + call[1:]  # fmi2DoStep → doStep, as FMI users name the calls
        return RunFault(self.name, now, f"{call} returned {text}: {self.last_message()}")

    def not_finite(self, now: float, values: Any = None) -> RunFault:
        """The fault naming the first Real output of the instance (of the channel of ``values``) that is NaN or
        infinite."""
        channel = next((c for c in self.output_channels if c.values is values), None)
        values, names = (self.out_values, self.outputs["Real"]) if channel is None else (channel.values, channel.names)
        index = next(i for i, v in enumerate(values) if not math.isfinite(v))
        return RunFault(self.name, now, f"output {names[index]} is {values[index]} ({self.last_message()})")

    def last_message(self) -> str:
        return self.messages[-1] if self.messages else "the FMU logged no message"

    def free(self) -> None:
        """Terminate (unless the instance failed), free, and remove the extraction the run owns."""
        if self.fmu is not None:
            try:
                if not self.failed:
                    self.fmu.terminate()
            except Exception:
                pass  # an instance in 'step failed' may refuse too; it is freed all the same
            try:
                pythonfmu_state.release(self.fmu)  # before the library may be unloaded
                self.fmu.freeInstance()
            except Exception:
                pass
            self.fmu = None
        if self.directory:
            if self.owns_directory:
                shutil.rmtree(self.directory, ignore_errors=True)
            self.directory = None


class CoSimulationSlave(Slave):
    """An FMU's own co-simulation interface: ``do_step`` is its ``fmi2DoStep``."""

    def _stepper(self) -> Callable[[Any, float, float, int], int]:
        return _raw_function(self.fmu, "fmi2DoStep")


def _port(variable: Any) -> Port:
    declared = getattr(variable, "declaredType", None)
    items = {}
    if variable.type == "Enumeration" and declared is not None:
        items = {int(item.value): item.name for item in getattr(declared, "items", [])}
    return Port(variable.name, variable.valueReference, variable.type, variable.causality, variable.variability,
                _bound(variable.min), _bound(variable.max), getattr(declared, "name", None), items,
                unit=unit_of(variable))  # fmt: skip


def unit_of(variable: Any) -> str | None:
    """A model variable's unit: its own, else its declared type's (fmpy reads only the variable's attribute)."""
    return getattr(variable, "unit", None) or getattr(getattr(variable, "declaredType", None), "unit", None)


def _feedthrough_inputs(md: Any) -> set[str]:
    """Inputs on which some output depends (FMI: no 'dependencies' attribute means every input), by every name they
    have: the model structure names a variable once, its aliases share its value reference."""
    def key(variable: Any) -> tuple[str, int]:
        return ("", variable.valueReference) if md.fmiVersion == "3.0" else \
            (BASE_TYPE.get(variable.type, variable.type), variable.valueReference)  # fmt: skip

    inputs = [v for v in md.modelVariables if v.causality == "input"]
    if any(unknown.dependencies is None for unknown in md.outputs):
        return {v.name for v in inputs}
    used = {key(d) for unknown in md.outputs for d in unknown.dependencies}
    return {v.name for v in inputs if key(v) in used}


def _start_value(kind: str, text: Any) -> Any:
    """A model description's start attribute as a value of the type (zero, false or empty when absent)."""
    if kind == "String":
        return "" if text is None else str(text)
    if text is None:
        return 0.0 if kind == "Real" else 0
    if kind == "Boolean":
        return 1 if str(text).strip() in ("true", "1") else 0
    return float(text) if kind == "Real" else int(text)


def _bound(value: Any) -> float | None:
    """A min or max attribute of the model description as a number (None when absent or not a number)."""
    try:
        bound = float(value)
    except (TypeError, ValueError):
        return None
    return bound if math.isfinite(bound) else None


# ---------------------------------------------------------------------------------------------------------------
# FMI calls without fmpy's per-call wrapper
# ---------------------------------------------------------------------------------------------------------------


def _bound_call(fmu: Any, name: str, references: Any, values: Any) -> Callable[[], int]:
    """An FMI getter or setter of the instance on fixed buffers, as a call without arguments returning the status.

    Every argument is a ctypes object made once and the function has no ``argtypes``: ctypes then passes them as
    they are, where with argtypes it checks and converts each pointer on every call (0.4 µs a call, an eighth of
    the cost of a cheap FMI call from Python)."""
    dll = _library(fmu, name)
    if dll is not None:
        function = getattr(dll, name)
        function.argtypes, function.restype = None, ctypes.c_int
    else:
        function = _raw_function(fmu, name)  # fmpy's wrapper, which converts the ctypes objects itself
    return functools.partial(function, ctypes.c_void_p(fmu.component), references,
                             ctypes.c_size_t(len(values)), values)  # fmt: skip


def _string_call(fmu: Any, name: str, references: Any) -> tuple[Callable[[], int], list[str]]:
    """fmi2SetString or fmi2GetString on a list of str (UTF-8 in C)."""
    n = len(references)
    values = [""] * n
    pointers = (ctypes.c_char_p * n)()
    function = _raw_function(fmu, name)
    component = ctypes.c_void_p(fmu.component)

    def set_strings() -> int:
        pointers[:] = [text.encode("utf-8") for text in values]
        return function(component, references, n, pointers)

    def get_strings() -> int:
        status = function(component, references, n, pointers)
        if status <= WARNING:
            values[:] = ["" if raw is None else raw.decode("utf-8", "replace") for raw in pointers]
        return status

    return (get_strings if name == "fmi2GetString" else set_strings), values


def _as_booleans(call: Callable[[], int], values: array.array) -> Callable[[], int]:
    """fmi2GetBoolean, its values made 0 or 1: any other fmi2Boolean an FMU returns is true."""

    def get_booleans() -> int:
        status = call()
        for i, value in enumerate(values):
            if value not in (0, 1):
                values[i] = 1
        return status

    return get_booleans


def _raw_function(fmu: Any, name: str) -> Callable[..., int]:
    """The FMU's own function, returning its status, without fmpy's Python wrapper per call (which checks the status
    and logs; the master checks the status itself). fmpy's wrapper where its table is absent."""
    dll = _library(fmu, name)
    if dll is not None:
        wrapped = fmu._functions[name]
        function = getattr(dll, name)
        function.argtypes, function.restype = wrapped.argtypes, wrapped.restype
        return function
    wrapped = getattr(fmu, name)

    def checked(*args: Any) -> int:
        try:
            wrapped(*args)
        except FMICallException as error:
            return error.status
        return 0

    return checked


#: what marks an FMU whose model runs Python in this process: this project's loader, or pythonfmu's own binary
_PYTHON_FMU_MARKERS = ("phri_fmu.cfg", "slavemodule.txt")


def _library(fmu: Any, name: str) -> ctypes.CDLL | None:
    """A fresh handle on the FMU's loaded library for calling ``name`` directly (None where fmpy's table lacks it).

    For an FMU that runs Python, ctypes.PyDLL: it keeps the GIL over the call, where CDLL lets go of it and the FMU's
    Python takes it straight back, two hand-overs per FMI call, slower still in a process with other threads (a Dask
    worker). Any other FMU gets CDLL, which releases the GIL as ctypes always does: such an FMU may run threads that
    call back into Python (the logger), and holding the GIL there could deadlock them."""
    functions, dll = getattr(fmu, "_functions", None), getattr(fmu, "dll", None)
    if not (isinstance(functions, dict) and name in functions and dll is not None):
        return None
    resources = Path(getattr(fmu, "unzipDirectory", "") or ".") / "resources"
    runs_python = any((resources / marker).is_file() for marker in _PYTHON_FMU_MARKERS)
    return (ctypes.PyDLL if runs_python else ctypes.CDLL)(None, handle=dll._handle)
