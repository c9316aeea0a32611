"""A scenario's events applied by the master (libcosim's scenarios and manipulators): what each may change, checked
against the FMUs' model descriptions, and the actions at each communication point that carry them out.

- ``set`` and ``ramp`` write an input no connection feeds, or a tunable parameter, before the exchange at their
  point: the exchange then propagates it, and the FMU steps from it. A connected input is refused: its connection
  sets it again at every point (``override`` is for that).
- ``override`` replaces, in the exchange's own copies (orchestrator.core.algorithms), the source of a connected input by
  a buffer of its own from its first point to its last, then puts the source back: the same operations run, so
  Gauss-Seidel, Jacobi and a schedule with loops all see the forced value, and a run without events runs the
  exchange untouched.

The master asks ``actions.get(n)`` only when there are events: a run without them pays one truth test per step.
"""

from __future__ import annotations

import math
from typing import Any, Callable

from orchestrator.core.fmi.ports import Port
from orchestrator.core.fmi.slave import Slave
from orchestrator.core.system_types import HOLD, Event
from orchestrator.errors import quote, suggest

#: the Python type a value of each FMI base type is held in a channel's buffer
_AS: dict[str, Callable[[Any], Any]] = {
    "Real": float,
    "Integer": int,
    "Enumeration": int,
    "Boolean": lambda v: int(bool(v)),
    "String": str,
}


def point_of(time: float, start: float, step: float) -> int:
    """The first communication point at or after ``time`` (a time on the grid, to rounding, is its own point)."""
    return max(0, math.ceil((time - start) / step - 1e-9))


def problems(events: tuple[Event, ...], slaves: dict[str, Slave], connected: set[str]) -> list[str]:
    """What each event cannot do to the FMUs: an unknown variable, an output, a fixed parameter, a value of the wrong
    type, a set of a connected input, an override of an unconnected one. ``connected``: 'instance.input' fed by a
    connection."""
    found = []
    for event in events:
        slave = slaves[event.target.instance]
        port = slave.ports.get(event.target.variable)
        name = str(event.target)
        if port is None:
            found.append(
                f"{event.field}: no variable {quote(event.target.variable)} in {event.target.instance}"
                f"{suggest(event.target.variable, list(slave.ports))}"
            )
        elif port.causality == "parameter" and port.variability != "tunable":
            found.append(
                f"{event.field}: {name} is a {port.variability} parameter: it cannot change during a run "
                f"(only tunable parameters and inputs can)"
            )
        elif port.causality not in ("input", "parameter"):
            what = {"output": "an output", "local": "a local variable"}.get(port.causality, port.causality)
            found.append(f"{event.field}: {name} is {what}, not an input or a tunable parameter")
        elif event.kind == "override" and name not in connected:
            found.append(f"{event.field}: {name} is not connected, so there is nothing to override: use set")
        elif event.kind != "override" and name in connected:
            found.append(f"{event.field}: {name} is connected: the connection sets it at every step; use override")
        elif (problem := _value_problem(event, port)) is not None:
            found.append(f"{event.field}: {problem}")
    return found


def _value_problem(event: Event, port: Port) -> str | None:
    values = event.value if event.kind == "ramp" else [event.value]
    if event.kind == "ramp" and port.type not in ("Real",):
        return f"{event.target} is {port.type}: only a Real variable can ramp"
    for value in values:
        if event.kind == "override" and value == HOLD:
            continue
        if (
            port.type == "String"
            and not isinstance(value, str)
            or port.type != "String"
            and isinstance(value, (str, list))
        ):
            return f"{quote(value)} is no value of {event.target}, a {port.type}"
        if port.type in ("Integer", "Enumeration") and value != int(value):
            return f"{value} is no value of {event.target}, an {port.type}"
    return None


def actions(
    events: tuple[Event, ...], slaves: dict[str, Slave], plans: list[list], start: float, step: float, last: int
) -> dict[int, list[Callable[[float], None]]]:
    """Communication point → what to do there before the exchange, in the scenario's order, an override's end
    before anything else at its point (so that another can begin where it ends). ``plans``: every operation list
    of the run's exchange, whose copies an override changes."""
    at: dict[int, list[tuple[int, Callable[[float], None]]]] = {}

    def add(n: int, action: Callable[[float], None], first: bool = False) -> None:
        if n <= last:
            at.setdefault(n, []).append((0 if first else 1, action))

    for event in events:
        slave = slaves[event.target.instance]
        port = slave.ports[event.target.variable]
        n1 = point_of(event.start, start, step)
        if event.kind == "set":
            add(n1, _setter(slave, port, _AS[port.type](event.value)))
            continue
        assert event.end is not None  # a ramp and an override have an end (the scenario checks it)
        if event.kind == "ramp":
            n2 = point_of(event.end, start, step)
            (v1, v2), t1, t2 = event.value, event.start, event.end
            for n in range(n1, n2 + 1):
                fraction = min(1.0, max(0.0, (start + n * step - t1) / (t2 - t1)))
                add(n, _setter(slave, port, v1 + (v2 - v1) * fraction))
        else:
            begin, end = _override(slave, port, event.value, plans)
            add(n1, begin)
            add(point_of(event.end, start, step), end, first=True)
    return {n: [action for _, action in sorted(listed, key=lambda item: item[0])] for n, listed in sorted(at.items())}


def _setter(slave: Slave, port: Port, value: Any) -> Callable[[float], None]:
    return lambda now: slave.set_start(port, value, now)


def _override(slave: Slave, port: Port, value: Any, plans: list[list]) -> tuple[Callable, Callable]:
    """The begin and the end of an override: every copy into the input's place in its channel's buffer pointed at
    a buffer of its own (the held or given value), then back at the connection's source."""
    channel = next(c for c in slave.input_channels if port.name in c.names)
    index = channel.names.index(port.name)
    places = [
        (copies, j)
        for plan in plans
        for (op_slave, _, values, copies, _, _) in plan
        if values is channel.values
        for j, (i, _, _) in enumerate(copies)
        if i == index
    ]
    forced = [None]
    originals = [copies[j] for copies, j in places]

    def begin(now: float) -> None:
        forced[0] = channel.values[index] if value == HOLD else _AS[port.type](value)
        for copies, j in places:
            copies[j] = (index, forced, 0)

    def end(now: float) -> None:
        for (copies, j), original in zip(places, originals):
            copies[j] = original

    return begin, end
