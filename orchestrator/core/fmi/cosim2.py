"""FMI 2.0 instances: what loading, instantiating, initialising and calling one means in FMI 2.0
(:class:`Fmi2Slave`), and the FMU's own co-simulation interface (:class:`Fmi2CoSimulationSlave`). FMI 2.0 Model
Exchange (:mod:`orchestrator.core.fmi.model_exchange`) shares the first."""

from __future__ import annotations

import array
from typing import Any, Callable

from fmpy.fmi2 import FMU2Slave, fmi2ValueReference

from orchestrator.core.fmi.calls import as_booleans, bound_call, raw_function, string_call
from orchestrator.core.fmi.log import callbacks2
from orchestrator.core.fmi.ports import C_TYPE, TYPECODE, Channel, Port
from orchestrator.core.fmi.slave import Slave


class Fmi2Slave(Slave):
    """An FMI 2.0 instance, of either interface."""

    instantiate_function = "fmi2Instantiate"

    @property
    def model_identifier(self) -> str:
        return self.md.coSimulation.modelIdentifier

    def _instantiate(self, echo_log: bool) -> None:
        self.callbacks = callbacks2(self, echo_log)
        self.fmu.instantiate(callbacks=self.callbacks, loggingOn=True)

    def _enter_initialization(self, start: float, stop: float) -> None:
        self.call(start, "setupExperiment", None, start, stop)
        self.call(start, "enterInitializationMode")

    def _load(self) -> Any:
        return FMU2Slave(
            guid=self.md.guid,
            unzipDirectory=self.directory,
            modelIdentifier=self.model_identifier,
            instanceName=self.name,
        )

    def _channel(self, kind: str, names: list[str], direction: str) -> Channel:
        function = f"fmi2{direction}{kind}"
        references = (fmi2ValueReference * len(names))(*[self.ports[n].vr for n in names])
        if kind == "String":
            call, texts = string_call(self.fmu, function, references)
            return Channel(kind, names, texts, call, function)
        values = array.array(TYPECODE[kind], bytes(array.array(TYPECODE[kind]).itemsize * len(names)))
        # array.array buffers, which Python reads, writes and sums several times faster than ctypes arrays (a sum:
        # 0.15 µs against 0.77), and ctypes views of the same memory for the FMI calls
        view = (C_TYPE[kind] * len(names)).from_buffer(values)
        call = bound_call(self.fmu, function, references, view)
        if kind == "Boolean" and direction == "Get":
            call = as_booleans(call, values)
        return Channel(kind, names, values, call, function)

    def set_start(self, port: Port, value: Any, now: float) -> None:
        """A parameter's or an input's start value, in initialisation mode."""
        setter = {
            "Real": "setReal",
            "Integer": "setInteger",
            "Enumeration": "setInteger",
            "Boolean": "setBoolean",
            "String": "setString",
        }[port.type]
        self.call(now, setter, [port.vr], [value])


class Fmi2CoSimulationSlave(Fmi2Slave):
    """An FMI 2.0 FMU's own co-simulation interface: ``do_step`` is its ``fmi2DoStep``."""

    def _stepper(self) -> Callable[[Any, float, float, int], int]:
        return raw_function(self.fmu, "fmi2DoStep")
