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

from orchestrator.core.algorithm_kinds import ALGORITHMS
from orchestrator.core.fmi.ports import BASE_TYPE, MAX_EVENT_ITERATIONS, WARNING, Channel
from orchestrator.core.fmi.slave import Slave
from orchestrator.core.system_types import Connection
from orchestrator.errors import RunFault, few

#: one operation: (slave, FMI call, its channel's buffer, copies into the buffer first, FMI function, check finite)
Operation = tuple[Slave, Callable[[], int], Any, list[tuple[int, Any, int]], str, bool]


def exchange(
    algorithm: str, order: list[str], slaves: dict[str, Slave], connections: tuple[Connection, ...]
) -> Callable[[float], None]:
    """The exchange of values at a communication point, as a function of the time (for the faults it reports)."""
    return _run(operations(algorithm, order, slaves, connections))


def reads(order: list[str], slaves: dict[str, Slave]) -> Callable[[float], None]:
    """Every output read again (Jacobi recording after the inputs are set, as Ecos samples)."""
    return _run([_get(slaves[name], channel) for name in order for channel in slaves[name].output_channels])


def set_again(algorithm: str, order: list[str], connection: Connection) -> bool:
    """Whether a connection's input is set again after the sweep: Gauss-Seidel, its source visited at or after its
    target (the loop back to a state-like FMU)."""
    return ALGORITHMS[algorithm].sets_again and order.index(connection.source.instance) >= order.index(
        connection.target.instance
    )


def operations(
    algorithm: str, order: list[str], slaves: dict[str, Slave], connections: tuple[Connection, ...]
) -> list[Operation]:
    forward: dict[str, dict[str, list]] = {name: {} for name in order}  # instance → kind → copies
    back: dict[str, dict[str, list]] = {name: {} for name in order}
    for connection in connections:
        target, source = slaves[connection.target.instance], slaves[connection.source.instance]
        kind = BASE_TYPE[target.ports[connection.target.variable].type]
        buffer, k = source.output_slot(connection.source.variable)
        index = target.inputs[kind].index(connection.target.variable)
        later = set_again(algorithm, order, connection)
        (back if later else forward)[target.name].setdefault(kind, []).append((index, buffer, k))
    sets = {
        name: [
            _set(slaves[name], c, forward[name][c.kind]) for c in slaves[name].input_channels if c.kind in forward[name]
        ]
        for name in order
    }
    gets = {name: [_get(slaves[name], c) for c in slaves[name].output_channels] for name in order}
    again = [
        _set(slaves[name], c, back[name][c.kind])
        for name in order
        for c in slaves[name].input_channels
        if c.kind in back[name]
    ]
    return ALGORITHMS[algorithm].arrange(order, sets, gets, again)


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
                raise slave.not_finite(now, values)

    run.plan = plan  # type: ignore[attr-defined]  # the events' overrides change its copies (orchestrator.core.events)
    return run


def plans(exchange: Callable[[float], None]) -> list[list[Operation]]:
    """Every operation list an exchange runs: its own, its segments', a loop's first and later iterations'."""
    found = []
    for part in getattr(exchange, "segments", [exchange]):
        if isinstance(part, FixedPoint):
            found += [part.run_once.plan, part.run_first.plan]  # type: ignore[attr-defined]
        else:
            found.append(part.plan)
    return found


# ---------------------------------------------------------------------------------------------------------------
# an exchange ordered output by output (orchestrator.core.schedule), and its algebraic loops solved
# ---------------------------------------------------------------------------------------------------------------


def scheduled(
    steps: list, slaves: dict[str, Slave], connections: tuple[Connection, ...], solver: Any = None
) -> Callable[[float], None]:
    """The exchange of a schedule's visits in their order (each instance's k-th visit its k-th part of channels);
    each :class:`~orchestrator.core.schedule.Loop` a :class:`FixedPoint` of ``solver``'s tolerance and iterations."""
    from orchestrator.core.schedule import Loop

    sources = {(c.target.instance, c.target.variable): c.source for c in connections}
    visited = {name: [0, 0] for name in slaves}  # the parts of inputs and of outputs used so far

    def operations_of(visit) -> list[Operation]:
        slave, parts = slaves[visit.instance], visited[visit.instance]
        found = []
        if visit.inputs:
            for channel in (c for c in slave.input_channels if c.part == parts[0]):
                copies = [
                    (i, *slaves[sources[(slave.name, name)].instance].output_slot(sources[(slave.name, name)].variable))
                    for i, name in enumerate(channel.names)
                ]
                found.append(_set(slave, channel, copies))
            parts[0] += 1
        if visit.outputs:
            found += [_get(slave, c) for c in slave.output_channels if c.part == parts[1]]
            parts[1] += 1
        return found

    segments: list[Callable[[float], None]] = []
    plain: list[Operation] = []
    for step in steps:
        if isinstance(step, Loop):
            if plain:
                segments.append(_run(plain))
                plain = []
            segments.append(FixedPoint(step, [op for visit in step.visits for op in operations_of(visit)], solver))
        else:
            plain += operations_of(step)
    if plain:
        segments.append(_run(plain))
    if len(segments) == 1:
        return segments[0]

    def run(now: float) -> None:
        for segment in segments:
            segment(now)

    run.segments = segments  # type: ignore[attr-defined]  # the master finds its loops there
    return run


class FixedPoint:
    """One algebraic loop solved at a communication point by fixed-point (Gauss-Seidel) iteration: its visits are
    repeated, each input set from its source's latest output, until an iteration leaves every input of the loop
    where it was and equal to its source's output, within ``tolerance`` (relative to the value, absolute below 1;
    other types than Real: equal). That is a solution of the loop's equations u = C(y), y = G(u) at this point.

    The first iterate sets each input the loop feeds back (whose source is read after it) from the previous
    communication point's solution; at the first point, from the input's start value (the scenario's, else the model
    description's): the buffers hold nothing yet, and 0 may be no value at all for the model (a pole).

    No step is repeated: the iterations only set inputs and read outputs at the communication point, so no FMU state
    is saved or restored, and every FMU then steps once, from the solution. For a co-simulation FMU that means
    outputs computed from the inputs just set, which FMI 2.0 and 3.0 co-simulation do not promise (a get after a set
    needs a step between, FMI 2.0.4 4.2.4, FMI 3.0.2 Step Mode); the Gauss-Seidel exchange asks it of every
    feedthrough already, and pythonfmu's FMUs and the test models compute their outputs as inputs are set (a strict
    FMU would need its state saved and its step repeated per iterate, which this master does not do).

    A Model Exchange FMU in the loop is evaluated as FMI has a loop solved at an event (FMI 2.0.4 3.2.3, FMI 3.0.2
    2.2.11 and its AlgebraicLoop3 example), which needs no FMU state either: the first changed discrete input puts
    it in Event Mode, where every iterate is set and its outputs read with its discrete states as they were (they
    move only in the event iteration); once the loop is solved, one fmi2NewDiscreteStates (fmi3UpdateDiscreteStates)
    per super-dense instant, the loop solved again after each, until no FMU asks for another instant and no input
    moves beyond the tolerance. So the iterates leave no trace in its discrete states: only the solution is
    committed. ``iterations`` and ``most`` count the iterations over the run, for the measurements."""

    def __init__(self, loop: Any, plan: list[Operation], solver: Any) -> None:
        self.loop, self.run_once = loop, _run(plan)
        self.run_first = _run(_from_start_values(plan))
        self.tolerance, self.max_iterations = solver.tolerance, solver.max_iterations
        self.watched = [
            (slave, channel_values, copies, slave.input_channels[_index(slave, channel_values)].names)
            for slave, _, channel_values, copies, _, _ in plan
            if copies
        ]
        # the Model Exchange instances of the loop: their discrete inputs are set in Event Mode while it is solved
        self.events: list[Any] = list(
            {
                id(op[0]): op[0]
                for op in plan  # duck-typed: core.fmi.model_exchange's
                if hasattr(op[0], "update_discrete_states")
            }.values()
        )
        self.started = False
        self.points = self.iterations = self.most = 0

    def __call__(self, now: float) -> None:
        for slave in self.events:
            slave.deferred = True
        try:
            self._solve(now)
            for _ in range(MAX_EVENT_ITERATIONS):
                pending = [slave for slave in self.events if slave.mode == "event"]
                if not pending:
                    return
                for slave in pending:  # a new super-dense instant each, then the loop solved at that instant
                    slave.update_discrete_states(now)
                # settled: the loop's inputs stayed within the tolerance, no FMU asked for another instant, and none
                # entered Event Mode anew
                if (
                    self._solve(now) == 1
                    and not any(slave.unsettled for slave in pending)
                    and [slave for slave in self.events if slave.mode == "event"] == pending
                ):
                    for slave in pending:
                        slave.resume(now)
                    return
            raise RunFault(
                self.events[0].name,
                now,
                f"the event iteration of an algebraic loop did not settle in "
                f"{MAX_EVENT_ITERATIONS} instants; the loop: "
                f"{few(self.loop.text.split(', '))}",
            )
        finally:
            for slave in self.events:
                slave.deferred = False

    def _solve(self, now: float) -> int:
        """Iterate until the loop's inputs settle, and say in how many iterations; a fault naming the loop after
        max_iterations."""
        before = [list(values) for _, values, _, _ in self.watched]
        first, self.started = not self.started, True
        for iteration in range(1, self.max_iterations + 1):
            (self.run_first if first and iteration == 1 else self.run_once)(now)
            worst, where = 0.0, None
            for (slave, values, copies, names), old in zip(self.watched, before):
                for (i, buffer, k), name in zip(copies, names):
                    value = values[i]
                    moved = max(_difference(value, old[i]), _difference(value, buffer[k]))
                    if moved > worst:
                        worst, where = moved, (slave, name)
                    old[i] = value
            if worst <= self.tolerance:
                self.points += 1
                self.iterations += iteration
                self.most = max(self.most, iteration)
                return iteration
        assert where is not None  # a loop that did not settle moved some input
        slave, name = where
        # what failed and the setting first, the loop's connections last: a message is cut at errors.LINE
        raise RunFault(
            slave.name,
            now,
            f"an algebraic loop did not converge in {self.max_iterations} iterations "
            f"(algebraic_loops.max_iterations): {slave.name}.{name} still moved by "
            f"{worst:.3g} in the last one (relative; tolerance {self.tolerance:g}); the "
            f"loop: {few(self.loop.text.split(', '))}",
        )


def _from_start_values(plan: list[Operation]) -> list[Operation]:
    """The loop's operations with each input fed back (its source read later in the loop, whose buffer holds
    nothing yet at the first point) copied from the input's start value instead."""
    read_at = {id(values): position for position, (_, _, values, copies, _, _) in enumerate(plan) if not copies}
    first = []
    for position, (slave, call, values, copies, function, finite) in enumerate(plan):
        names = slave.input_channels[_index(slave, values)].names if copies else []
        starts = [slave.start_of(name) for name in names]
        changed = [
            (i, starts, i) if read_at.get(id(buffer), -1) >= position else (i, buffer, k) for i, buffer, k in copies
        ]
        first.append((slave, call, values, changed, function, finite))
    return first


def _index(slave: Slave, values: Any) -> int:
    return next(i for i, c in enumerate(slave.input_channels) if c.values is values)


def _difference(a: Any, b: Any) -> float:
    """|a − b| relative to the larger magnitude above 1; another type's values: 0 when equal, else infinite."""
    if isinstance(a, float) or isinstance(b, float):
        return abs(a - b) / max(1.0, abs(a), abs(b)) if a != b else 0.0
    return 0.0 if a == b else math.inf
