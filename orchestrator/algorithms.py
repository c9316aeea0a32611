"""The master's algorithms: in what order, at a communication point, outputs are read and inputs set.

- ``gauss-seidel``: the instances are visited in the order of the connection graph (or the order given); each one
  gets its inputs from its sources' current outputs, then its outputs are read. Feedthrough chains (arm → human →
  estimator → controller) therefore carry no delay. Inputs whose source comes later in the order (the loop back to a
  state-like FMU) are set again once every output is known.
- ``jacobi``: every output is read first, then every input is set: each feedthrough connection adds one step of
  delay, as in a parallel master.

Either way the exchange is one flat list of operations built once (a channel's values copied from their sources,
then its FMI call), run at every communication point without a method call per FMU and per direction: the
master's own cost per step is what this saves. A Real-only system has one operation per FMU and direction, as
before the other types existed.
"""

from __future__ import annotations

import math
from typing import Any, Callable

from .scenario import Connection
from .slaves import BASE_TYPE, WARNING, Channel, Slave

#: one operation: (slave, FMI call, its channel's buffer, copies into the buffer first, FMI function, check finite)
Operation = tuple[Slave, Callable[[], int], Any, list[tuple[int, Any, int]], str, bool]


def exchange(algorithm: str, order: list[str], slaves: dict[str, Slave],
             connections: tuple[Connection, ...]) -> Callable[[float], None]:  # fmt: skip
    """The exchange of values at a communication point, as a function of the time (for the faults it reports)."""
    return _run(operations(algorithm, order, slaves, connections))


def reads(order: list[str], slaves: dict[str, Slave]) -> Callable[[float], None]:
    """Every output read again (Jacobi recording after the inputs are set, as Ecos samples)."""
    return _run([_get(slaves[name], channel) for name in order for channel in slaves[name].output_channels])


def set_again(algorithm: str, order: list[str], connection: Connection) -> bool:
    """Whether a connection's input is set again after the sweep: Gauss-Seidel, its source visited at or after its
    target (the loop back to a state-like FMU)."""
    return algorithm == "gauss-seidel" and order.index(connection.source.instance) >= \
        order.index(connection.target.instance)  # fmt: skip


def operations(algorithm: str, order: list[str], slaves: dict[str, Slave],
               connections: tuple[Connection, ...]) -> list[Operation]:  # fmt: skip
    forward: dict[str, dict[str, list]] = {name: {} for name in order}  # instance → kind → copies
    back: dict[str, dict[str, list]] = {name: {} for name in order}
    for connection in connections:
        target, source = slaves[connection.target.instance], slaves[connection.source.instance]
        kind = BASE_TYPE[target.ports[connection.target.variable].type]
        buffer, k = source.output_slot(connection.source.variable)
        index = target.inputs[kind].index(connection.target.variable)
        later = set_again(algorithm, order, connection)
        (back if later else forward)[target.name].setdefault(kind, []).append((index, buffer, k))
    sets = {name: [_set(slaves[name], c, forward[name][c.kind]) for c in slaves[name].input_channels
                   if c.kind in forward[name]] for name in order}  # fmt: skip
    gets = {name: [_get(slaves[name], c) for c in slaves[name].output_channels] for name in order}
    again = [_set(slaves[name], c, back[name][c.kind]) for name in order for c in slaves[name].input_channels
             if c.kind in back[name]]  # fmt: skip
    if algorithm == "gauss-seidel":
        return [op for name in order for op in sets[name] + gets[name]] + again
    return [op for name in order for op in gets[name]] + [op for name in order for op in sets[name]]


def _set(slave: Slave, channel: Channel, copies: list) -> Operation:
    return (slave, channel.call, channel.values, copies, channel.function, False)


def _get(slave: Slave, channel: Channel) -> Operation:
    return (slave, channel.call, channel.values, [], channel.function, channel.kind == "Real")


def _run(plan: list[Operation]) -> Callable[[float], None]:
    isfinite = math.isfinite

    def run(now: float) -> None:
        for slave, call, values, copies, function, finite in plan:
            for index, buffer, k in copies:
                values[index] = buffer[k]
            status = call()
            if status > WARNING:
                raise slave.fault(now, function, status)
            if finite and not isfinite(sum(values)):
                raise slave.not_finite(now)

    return run
