"""What a run records (libcosim's "observer"): the signals' buffers read at each recorded communication point into
a :class:`TraceStore`, and the run's result.

Every column is a double in the trace: Integer, Enumeration and Boolean values are exact there (an fmi2Integer
has 32 bits), and a String is its number in the run's string table (``RunResult.strings``). ``RunResult.types``
says each column's FMI type and ``RunResult.items`` an Enumeration's item names, for the CSV and meta.json.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, Callable

import numpy as np

from orchestrator.core.fmi.ports import WARNING
from orchestrator.core.fmi.slave import Slave
from orchestrator.core.system_types import Signal
from orchestrator.core.traces import TraceStore
from orchestrator.errors import RunFault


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
    types: list[str] = field(default_factory=list)  # each signal's FMI type (Real when empty)
    strings: list[str] = field(default_factory=list)  # a String column's values are indices into this list
    items: dict[str, dict[int, str]] = field(default_factory=dict)  # an Enumeration column's item names
    realtime: dict[str, Any] | None = (
        None  # the pacing's statistics (orchestrator.core.pacing.Pacer.report); None: unpaced
    )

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

    def texts(self, name: str) -> list[str]:
        """A String column as its texts."""
        return [self.strings[int(code)] for code in self.column(name)]

    @property
    def typed(self) -> bool:
        """Whether any column is not Real (the CSV then formats each column by its type)."""
        return any(kind != "Real" for kind in self.types)


class Recorder:
    """The recorded signals of one run: their buffers, types and item names, and the row the step loop adds."""

    def __init__(self, record: tuple[Signal, ...], slaves: dict[str, Slave]) -> None:
        self.names = [str(s) for s in record]
        self.ports = [slaves[s.instance].ports[s.variable] for s in record]
        self.types = [port.type for port in self.ports]
        self.items = {name: port.items for name, port in zip(self.names, self.ports) if port.items}
        self.strings: dict[str, int] = {}  # a recorded text → its number in the trace
        self._record, self._slaves = record, slaves

    def row(self) -> Callable[[float], list[float]]:
        """The function of the time that reads every recorded buffer (after the slaves are instantiated); a String
        is recorded as its number in the run's string table, which holds the texts recorded, no others."""
        slots = []
        for signal, port in zip(self._record, self.ports):
            slave = self._slaves[signal.instance]
            if port.causality == "output":
                slots.append(slave.output_slot(port.name))
            elif any(port.name in c.names for c in slave.input_channels):
                slots.append(slave.input_slot(port.name))
            else:
                slots.append(slave.probe_slot(port.name))
        if "String" not in self.types:
            row = lambda now: [now] + [buffer[k] for buffer, k in slots]  # noqa: E731
        else:
            strings = self.strings
            typed = [(buffer, k, kind == "String") for (buffer, k), kind in zip(slots, self.types)]
            row = lambda now: (  # noqa: E731 - a closure built once, called at every recorded point
                [now]
                + [strings.setdefault(buffer[k], len(strings)) if text else buffer[k] for buffer, k, text in typed]
            )
        probes = [(slave, channel) for slave in self._slaves.values() for channel in slave.probe_channels]
        if not probes:
            return row

        def probed(now: float) -> list[Any]:
            for slave, channel in probes:  # the variables no exchange reads, read for this row
                status = channel.call()
                if status > WARNING:
                    raise slave.fault(now, channel.function, status)
            return row(now)

        return probed

    def result(self, trace: TraceStore, fault: RunFault | None, *timings: Any) -> RunResult:
        strings = sorted(self.strings, key=self.strings.__getitem__)
        return RunResult(
            self.names,
            trace,
            fault is None,
            fault,
            *timings,
            types=self.types,
            strings=strings,  # type: ignore[misc]
            items=self.items,
        )
