"""An FMI 3.0 co-simulation FMU behind the master's slave interface (:class:`orchestrator.core.fmi.slave.Slave`).

The master sees an FMI 3.0 FMU as it sees a 2.0 one: ports of the types Real, Integer, Enumeration, Boolean and
String (Float32 and Float64 are Real; Int8 to UInt64 are Integer), and an array as its elements, ``u[1]`` … ``u[n]``
(``m[1,2]`` for more dimensions, the last index the fastest, as FMI 3.0 lays them out), each a port of its own; a
connection or a record of the whole array's name takes every element. The channels of one base type call one
``fmi3Get<T>``/``fmi3Set<T>`` per FMI 3.0 type present, on whole variables (an array moves as one value reference);
an input array connected only in part keeps its other elements at their start values.

An FMI 3.0 Model Exchange FMU is :class:`orchestrator.core.fmi.model_exchange.Fmi3ModelExchangeSlave`, on these ports and calls.
What this master does not do with FMI 3.0: Scheduled Execution, co-simulation's event mode, Binary and Clock
variables and variables tied to a clock (refused where a scenario uses one), dimensions changed by structural
parameters after the FMU is loaded.
"""

from __future__ import annotations

import array
import ctypes
import functools
import itertools
import math
from typing import Any, Callable

from fmpy.fmi3 import FMU3Slave, fmi3ValueReference

from orchestrator.core import limits
from orchestrator.core.fmi.calls import raw_function
from orchestrator.core.fmi.log import callback3
from orchestrator.core.fmi.ports import WARNING, Channel, Port, bound, feedthrough_inputs, unit_of
from orchestrator.core.fmi.slave import Slave
from orchestrator.errors import RunFault, SetupError

#: the master's base type of each FMI 3.0 type (Binary and Clock have none: refused where used)
FAMILY = {
    "Float32": "Real",
    "Float64": "Real",
    "Int8": "Integer",
    "UInt8": "Integer",
    "Int16": "Integer",
    "UInt16": "Integer",
    "Int32": "Integer",
    "UInt32": "Integer",
    "Int64": "Integer",
    "UInt64": "Integer",
    "Boolean": "Boolean",
    "String": "String",
    "Enumeration": "Enumeration",
}
#: the C type of each numeric FMI 3.0 type (an Enumeration is an Int64)
C_TYPE: dict[str, Any] = {
    "Float32": ctypes.c_float,
    "Float64": ctypes.c_double,
    "Int8": ctypes.c_int8,
    "UInt8": ctypes.c_uint8,
    "Int16": ctypes.c_int16,
    "UInt16": ctypes.c_uint16,
    "Int32": ctypes.c_int32,
    "UInt32": ctypes.c_uint32,
    "Int64": ctypes.c_int64,
    "UInt64": ctypes.c_uint64,
    "Boolean": ctypes.c_bool,
    "Enumeration": ctypes.c_int64,
}
#: the range of each integer type (an FMI 2.0 Integer or Enumeration is 32 bits)
INTEGER_RANGE = {
    "Int8": (-(2**7), 2**7 - 1),
    "UInt8": (0, 2**8 - 1),
    "Int16": (-(2**15), 2**15 - 1),
    "UInt16": (0, 2**16 - 1),
    "Int32": (-(2**31), 2**31 - 1),
    "UInt32": (0, 2**32 - 1),
    "Int64": (-(2**63), 2**63 - 1),
    "UInt64": (0, 2**64 - 1),
    "Enumeration": (-(2**63), 2**63 - 1),
}


def ports(md: Any, where: str = "the FMU") -> dict[str, Port]:
    """The model description's variables as the master's ports, an array as its elements; an array of more than
    ``limits.MAX_ARRAY_ELEMENTS`` elements (or of none) is refused in one line."""
    found: dict[str, Port] = {}
    for variable in md.modelVariables:
        fmi_type = variable.type
        family = FAMILY.get(fmi_type, fmi_type)  # Binary, Clock: kept under their own names, refused where used
        if getattr(variable, "clocks", None) and variable.type != "Clock":
            family = f"clocked {fmi_type}"  # readable in event mode only, which this master does not use: refused
        declared = getattr(variable, "declaredType", None)
        items = {int(item.value): item.name for item in getattr(declared, "items", []) or []}
        shape = [_extent(d, md) for d in variable.dimensions]
        if shape and not 0 < math.prod(shape) <= limits.MAX_ARRAY_ELEMENTS:
            raise SetupError(
                [
                    f"{where}: array {variable.name} has {' × '.join(map(str, shape))} elements; this master "
                    f"takes arrays of 1 to {limits.MAX_ARRAY_ELEMENTS:,}"
                ]
            )
        indices = itertools.product(*map(range, shape))
        names = (
            [f"{variable.name}[{','.join(str(i + 1) for i in index)}]" for index in indices]
            if shape
            else [variable.name]
        )
        for element, name in enumerate(names):
            found[name] = Port(
                name,
                variable.valueReference,
                family,
                variable.causality,
                variable.variability,
                bound(variable.min),
                bound(variable.max),
                getattr(declared, "name", None),
                items,
                fmi_type=fmi_type,
                element=element,
                size=len(names),
                array=variable.name if shape else None,
                unit=unit_of(variable),
            )
    return found


def _extent(dimension: Any, md: Any) -> int:
    """One dimension's size: its start, or the start value of the structural parameter it names."""
    if dimension.start is not None:
        return int(dimension.start)
    parameter = dimension.variable or next(v for v in md.modelVariables if v.valueReference == dimension.valueReference)
    return int(parameter.start)


def start_values(port: Port, start: Any) -> list[Any]:
    """A variable's start values as the model description gives them (a space-separated list for an array, or one
    value for every element), else zeros (false, empty)."""
    if port.type == "String":
        return [("" if start is None else str(start))] * port.size
    convert: Callable[[str], Any] = {"Real": float, "Boolean": lambda t: t in ("true", "1")}.get(port.type, int)
    texts = str(start).split() if start is not None else ["0"]
    if len(texts) == 1:
        texts *= port.size
    return [convert(t) for t in texts] if len(texts) == port.size else [convert("0")] * port.size


class Fmi3CoSimulationSlave(Slave):
    """An FMI 3.0 FMU's co-simulation interface: ``do_step`` is its ``fmi3DoStep`` (no event mode, no early return)."""

    instantiate_function = "fmi3InstantiateCoSimulation"

    @property
    def model_identifier(self) -> str:
        return self.md.coSimulation.modelIdentifier

    def __init__(self, name: str, path: Any, md: Any) -> None:
        super().__init__(name, path, md)
        self.ports = ports(md, f"fmus.{name}")
        by_variable = feedthrough_inputs(md)  # variable names: an array's elements each
        self.feedthrough_inputs = {p.name for p in self.ports.values() if (p.array or p.name) in by_variable}
        self.sizes = {p.vr: p.size for p in self.ports.values()}  # value reference → its number of values
        starts = {v.valueReference: v.start for v in md.modelVariables}
        self.current: dict[int, Any] = {}  # value reference → the values of the whole variable the master sets from
        self.set_buffers: dict[int, list[tuple[Any, int, bool]]] = {}  # value reference → (C buffer, offset, text)
        for port in self.ports.values():
            if port.vr not in self.current and port.causality in ("input", "parameter") and port.fmi_type in FAMILY:
                self.current[port.vr] = start_values(port, starts[port.vr])

    def _bind(self) -> None:
        self.set_buffers = {}
        super()._bind()

    def _load(self) -> Any:
        return FMU3Slave(
            guid=self.md.guid,
            unzipDirectory=self.directory,
            modelIdentifier=self.model_identifier,
            instanceName=self.name,
        )

    def _instantiate(self, echo_log: bool) -> None:
        self.log_message = callback3(self, echo_log)
        self.fmu.instantiate(loggingOn=True, logMessage=self.log_message)

    def _enter_initialization(self, start: float, stop: float) -> None:
        self.call(start, "enterInitializationMode", None, start, stop)

    def _stepper(self) -> Callable[[Any, float, float, int], int]:
        raw = raw_function(self.fmu, "fmi3DoStep")
        event, terminate, early, last = ctypes.c_bool(), ctypes.c_bool(), ctypes.c_bool(), ctypes.c_double()
        event_out, terminate_out, early_out, last_out = (ctypes.byref(x) for x in (event, terminate, early, last))

        def do_step(instance: Any, t: float, h: float, no_set_prior: int) -> int:
            status = raw(instance, t, h, no_set_prior, event_out, terminate_out, early_out, last_out)
            if terminate.value and status <= WARNING:
                raise RunFault(
                    self.name,
                    t,
                    f"fmi3DoStep asked to end the simulation at t = {last.value:.9g} s "
                    f"(terminateSimulation): {self.last_message()}",
                )
            return status

        return do_step

    def _channel(self, kind: str, names: list[str], direction: str) -> Channel:
        """One base type's connected inputs or read outputs: per FMI 3.0 type a call on whole variables, its values
        scattered into (or gathered from) the channel's buffer, one value per element in ``names``' order."""
        values: Any = array.array("d", [0.0] * len(names)) if kind == "Real" else [self._zero(kind)] * len(names)
        groups = []
        for fmi_type in dict.fromkeys(str(self.ports[n].fmi_type) for n in names):  # every FMI 3.0 port has one
            members = [
                (position, self.ports[n]) for position, n in enumerate(names) if self.ports[n].fmi_type == fmi_type
            ]
            variables = list(dict.fromkeys(port.vr for _, port in members))
            offsets = dict(zip(variables, itertools.accumulate([0] + [self.sizes[vr] for vr in variables])))
            total = sum(self.sizes[vr] for vr in variables)
            # positions in the channel and in the call's values (a variable's elements are contiguous there)
            pairs = [(position, offsets[port.vr] + port.element) for position, port in members]
            groups.append(self._group(fmi_type, direction, variables, total, pairs, values))
        function = f"fmi3{direction}{'/'.join(dict.fromkeys(str(self.ports[n].fmi_type) for n in names))}"
        if len(groups) == 1:  # one FMI call per step, no loop around it
            return Channel(kind, names, values, groups[0], function)

        def call() -> int:
            worst = 0
            for run in groups:
                status = run()
                if status > WARNING:
                    return status
                worst = max(worst, status)
            return worst

        return Channel(kind, names, values, call, function)

    def _group(
        self, fmi_type: str, direction: str, variables: list[int], total: int, pairs: list[tuple[int, int]], values: Any
    ) -> Callable[[], int]:
        name = f"fmi3{direction}{'Int64' if fmi_type == 'Enumeration' else fmi_type}"
        references = (fmi3ValueReference * len(variables))(*variables)
        function = raw_function(self.fmu, name)
        component = ctypes.c_void_p(self.fmu.component)
        # whole Float64 variables in the channel's own order (an FMU's arrays, all connected): the call reads and
        # writes the channel's values in place, with no copy
        in_place = fmi_type == "Float64" and len(values) == total and all(p == j for p, j in pairs)
        if fmi_type == "String":
            buffer: Any = (ctypes.c_char_p * total)()
        elif in_place:
            buffer = (ctypes.c_double * total).from_buffer(values)
        else:
            buffer = (C_TYPE[fmi_type] * total)()
        # an input variable's elements the system does not set keep the values the master knows of it
        if direction == "Set":
            offset = 0
            for vr in variables:
                self.set_buffers.setdefault(vr, []).append((buffer, offset, fmi_type == "String"))
                for j, value in enumerate(self.current[vr]):
                    buffer[offset + j] = value.encode("utf-8") if fmi_type == "String" else value
                offset += self.sizes[vr]
        bound = functools.partial(
            function, component, references, ctypes.c_size_t(len(variables)), buffer, ctypes.c_size_t(total)
        )
        if in_place:
            return bound
        if direction == "Get":
            if fmi_type == "String":

                def get() -> int:
                    status = bound()
                    if status <= WARNING:  # the pointers are the FMU's only when it succeeded
                        for position, j in pairs:
                            values[position] = "" if buffer[j] is None else buffer[j].decode("utf-8", "replace")
                    return status
            elif fmi_type == "Boolean":

                def get() -> int:
                    status = bound()
                    for position, j in pairs:
                        values[position] = 1 if buffer[j] else 0
                    return status
            else:

                def get() -> int:
                    status = bound()
                    for position, j in pairs:
                        values[position] = buffer[j]
                    return status

            return get
        if fmi_type == "String":

            def set_strings() -> int:
                for position, j in pairs:
                    buffer[j] = values[position].encode("utf-8")
                return bound()

            return set_strings

        def set_values() -> int:
            for position, j in pairs:
                buffer[j] = values[position]
            return bound()

        return set_values

    def start_of(self, name: str) -> Any:
        """An input's value before the exchange sets it: the one the master knows (its start value, or the
        scenario's), a Boolean 0 or 1 as the channels hold it."""
        port = self.ports[name]
        value = self.current[port.vr][port.element]
        return int(value) if port.type == "Boolean" else value

    @staticmethod
    def _zero(kind: str) -> Any:
        return "" if kind == "String" else 0

    def set_start(self, port: Port, value: Any, now: float) -> None:
        """A parameter's or an input's start value, in initialisation mode: the whole variable is set, an array's
        other elements at the values the master knows of them."""
        known = self.current.setdefault(port.vr, start_values(port, None))
        known[port.element] = value
        for buffer, offset, text in self.set_buffers.get(port.vr, []):  # the channels set it from now on
            buffer[offset + port.element] = value.encode("utf-8") if text else value
        fmi_type = "Int64" if port.fmi_type == "Enumeration" else port.fmi_type
        self.call(now, f"set{fmi_type}", [port.vr], list(known))
