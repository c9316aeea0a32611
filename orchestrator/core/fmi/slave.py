"""One FMU instance behind the one small interface the algorithms use, whatever FMI version and interface it runs
through: the abstract :class:`Slave`, whose docstring states FMI's call sequence as the master keeps it.

A slave holds the instance's ports and, per FMI base type, a :class:`~orchestrator.core.fmi.ports.Channel` of the
inputs the system sets and one of the outputs it reads: a value buffer and the FMI call bound to it (``fmi2SetReal``
on the Real inputs' buffer, and so on). The algorithms copy values between buffers and call the channels;
``do_step`` advances the instance one communication step. The kinds: FMI 2.0 co-simulation
(:mod:`orchestrator.core.fmi.cosim2`), FMI 3.0 co-simulation (:mod:`orchestrator.core.fmi.cosim3`), and Model
Exchange of both, integrated between communication points by the master (:mod:`orchestrator.core.fmi.model_exchange`).

The Real channel's buffer and calls are also the attributes ``in_values``, ``out_values``, ``set_inputs`` and
``get_outputs``: the paper's system is Real only, and its exchange reads them directly.
"""

from __future__ import annotations

import array
import math
import shutil
from abc import ABC, abstractmethod
from collections import deque
from pathlib import Path
from typing import Any, Callable

from fmpy.fmi1 import FMICallException

from orchestrator.core.fmi import pythonfmu_state
from orchestrator.core.fmi.log import STATUS
from orchestrator.core.fmi.ports import (  # noqa: F401 - the interface's vocabulary, named here too
    BASE_TYPE,
    KINDS,
    MAX_EVENT_ITERATIONS,
    WARNING,
    Channel,
    Port,
    feedthrough_inputs,
    port_of,
    start_value,
)
from orchestrator.errors import RunFault


class Slave(ABC):
    """One FMU instance behind the interface the master, the algorithms and the recorder use: its ports, the FMI
    instance, its channels; :meth:`call` and ``do_step`` report faults with the instance's name, the time and the
    FMU's own last message. A kind of FMU (an FMI version, an interface) is a subclass that says how its library is
    loaded, instantiated and initialised, how a channel calls it, how a start value is set and how it steps.

    The master calls it in FMI's order (FMI 2.0 section 4.2.4, FMI 3.0 section 4.2.1), the same for every kind:

    1. ``instantiate(start, stop, echo_log, extracted)``: load the library from the archive's extraction (the
       master extracts it: :func:`orchestrator.core.fmi.archive.extraction`), instantiate (fmi2Instantiate,
       fmi3InstantiateCoSimulation or ...ModelExchange), bind a channel per base type to the connected inputs, the
       read outputs and the recorded others, and enter initialisation mode (FMI 2.0: fmi2SetupExperiment first);
    2. ``set_start(port, value, now)`` for each parameter and start value the scenario gives, then the input
       channels' calls with the inputs' start values and the outputs' reads (initialisation mode);
    3. ``exit_initialization(now)``;
    4. each communication step: the input channels' calls (fmi2Set*, fmi3Set*), ``do_step(component, t, h,
       no_prior_state)`` (the FMU's own fmi2DoStep or fmi3DoStep, or the master's integration of a Model Exchange
       FMU), the output channels' calls (fmi2Get*, fmi3Get*); a status above :data:`WARNING` becomes
       :meth:`fault`;
    5. ``free()``: terminate unless a call failed (the standards allow no terminate then), free the instance, and
       remove the extraction the run owns.
    """

    interface = "co-simulation"
    #: the FMI function that made the instance, for a fault's message
    instantiate_function = ""

    def __init__(self, name: str, path: Path, md: Any) -> None:
        self.name, self.path, self.md = name, Path(path), md
        self.ports = {v.name: port_of(v) for v in md.modelVariables}
        self.feedthrough_inputs = feedthrough_inputs(md)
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

    # -- what each kind says ------------------------------------------------------------------------------------

    @property
    @abstractmethod
    def model_identifier(self) -> str:
        """The name of the FMU's library for this interface."""

    @abstractmethod
    def _load(self) -> Any:
        """fmpy's object for the library in the extraction (``self.directory``), not yet instantiated."""

    @abstractmethod
    def _instantiate(self, echo_log: bool) -> None:
        """Instantiate, with a logger that keeps the FMU's messages (and prints them with ``echo_log``)."""

    @abstractmethod
    def _enter_initialization(self, start: float, stop: float) -> None:
        """Set up the experiment and enter initialisation mode."""

    @abstractmethod
    def _channel(self, kind: str, names: list[str], direction: str) -> Channel:
        """A channel of one base type: its buffer, and the FMI call (``direction``: Set or Get) bound to it."""

    @abstractmethod
    def set_start(self, port: Port, value: Any, now: float) -> None:
        """A parameter's or an input's start value, in initialisation mode."""

    @abstractmethod
    def _stepper(self) -> Callable[[Any, float, float, int], int]:
        """``do_step(component, t, h, noSetFMUStatePriorToCurrentPoint)``, returning the FMI status."""

    # -- shared by every kind -----------------------------------------------------------------------------------

    # -- setup --------------------------------------------------------------------------------------------------

    def instantiate(self, start: float, stop: float, echo_log: bool, extracted: tuple[str, bool]) -> None:
        """Load the library from the extraction the master made (``extracted``: its folder, and whether the run owns
        it and removes it at :meth:`free`), instantiate, set up the experiment and enter initialisation mode; bind
        the channels."""
        self.failed = False
        self.directory, self.owns_directory = extracted
        try:
            self.fmu = self._load()
        except Exception as error:  # fmpy: the library does not load, or lacks an FMI function
            raise RunFault(
                self.name, start, f"the FMU's binary cannot be used here: {str(error).splitlines()[0][:200]}"
            ) from None
        try:
            with pythonfmu_state.instantiating(self.fmu):
                self._instantiate(echo_log)
        except Exception as error:
            self.fmu = None
            raise RunFault(
                self.name, start, f"{self.instantiate_function} failed ({error}): {self.last_message()}"
            ) from None
        self._bind()
        self._enter_initialization(start, stop)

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

    def exit_initialization(self, now: float) -> None:
        self.call(now, "exitInitializationMode")

    def start_of(self, name: str) -> Any:
        """An input's value before the exchange sets it: the scenario's start value, else the model description's,
        else zero (false, empty), as its channel's buffer holds it (a Boolean 0 or 1)."""
        given = [value for port, value in self.start_values if port.name == name]
        if given:
            return int(given[-1]) if self.ports[name].type == "Boolean" else given[-1]
        declared = next((v.start for v in self.md.modelVariables if v.name == name), None)
        return start_value(self.ports[name].type, declared)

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
