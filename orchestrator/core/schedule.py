"""The Gauss-Seidel exchange ordered output by output, from each FMU's model structure (issue 36).

:func:`orchestrator.core.structure.graph_order` orders whole instances: an instance comes after every instance that feeds
one of its feedthrough inputs. Instances can form a cycle that way while their outputs do not: ``a.y -> b.u`` and
``b.x -> a.u``, where ``b.x`` depends on no input (its ``dependencies=""``), is a chain b.x, a.u, a.y, b.u. So when the
instances form a cycle, the reads and writes themselves are ordered: an input is set once its source output is read,
an output read once every input it depends on is set (the ModelStructure's dependencies; an output that declares
none depends on every input, as FMI 2.0 and 3.0 say), and an instance is visited as often as that takes. The values
are then those of the same communication point everywhere: no delay.

A cycle among the reads and writes is an algebraic loop: its outputs depend, through the connections, on
themselves. It is refused, unless the scenario asks for it to be solved (``algebraic_loops``): the loop is then one
:class:`Loop` step, iterated at each communication point until its inputs settle (:mod:`orchestrator.core.algorithms`).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

from orchestrator.core.fmi.ports import BASE_TYPE
from orchestrator.core.fmi.slave import Slave


@dataclass(frozen=True)
class Visit:
    """One visit of an instance: the connected inputs it sets, then the outputs it reads."""

    instance: str
    inputs: tuple[str, ...]
    outputs: tuple[str, ...]


@dataclass(frozen=True)
class Loop:
    """An algebraic loop: its visits repeated until the loop's inputs settle; ``text`` names its connections."""

    visits: tuple[Visit, ...]
    text: str
    instances: tuple[str, ...]


Step = Visit | Loop


def dependencies(slave: Slave) -> dict[str, set[str]]:
    """Each output port of the instance → the input ports it depends on, by the model structure (an output with no
    declared dependencies, or not listed, depends on every input; an FMI 3.0 array's elements on its dependencies'
    elements). Variables are matched by value reference, not by name: an alias (FMI 3.0 ``<Alias>``, or an FMI 2.0
    variable sharing another's reference) is the variable it names, and the model structure lists only one name."""
    inputs = {p.name for p in slave.ports.values() if p.causality == "input"}
    by_reference: dict[tuple[str, int], list[str]] = {}  # a variable → its ports: an array's elements, its aliases
    for port in slave.ports.values():
        by_reference.setdefault(reference_key(slave.md, port.type, port.vr), []).append(port.name)
    declared: dict[tuple[str, int], set[str] | None] = {}
    for unknown in slave.md.outputs:
        named = (
            None
            if unknown.dependencies is None
            else {
                e
                for d in unknown.dependencies
                for e in by_reference.get(reference_key(slave.md, d.type, d.valueReference), [])
                if e in inputs
            }
        )
        declared[reference_key(slave.md, unknown.variable.type, unknown.variable.valueReference)] = named
    found = {}
    for port in slave.ports.values():
        if port.causality == "output":
            named = declared.get(reference_key(slave.md, port.type, port.vr))
            found[port.name] = set(inputs) if named is None else named
    return found


def reference_key(md: Any, kind: str, vr: int) -> tuple[str, int]:
    """What identifies a variable: its value reference, unique in FMI 3.0 and per base type in FMI 2.0 (an
    Enumeration shares the Integers' references)."""
    return ("", vr) if md.fmiVersion == "3.0" else (BASE_TYPE.get(kind, kind), vr)


def plan(connections: tuple, slaves: dict[str, Slave]) -> list[Step]:
    """The exchange's steps: visits in an order that sets every connected input after its source is read and reads
    every read output after the inputs it depends on are set; each cycle among them one :class:`Loop`."""
    rank = {name: i for i, name in enumerate(slaves)}
    nodes: list[tuple[str, str, str]] = []  # (kind 'in' or 'out', instance, port)
    for name, slave in slaves.items():
        nodes += [("in", name, port) for kind in slave.inputs.values() for port in kind]
        nodes += [("out", name, port) for kind in slave.outputs.values() for port in kind]
    index = {node: i for i, node in enumerate(nodes)}
    successors: list[list[int]] = [[] for _ in nodes]
    for connection in connections:
        source = index[("out", connection.source.instance, connection.source.variable)]
        successors[source].append(index[("in", connection.target.instance, connection.target.variable)])
    for name, slave in slaves.items():
        for output, inputs in dependencies(slave).items():
            if ("out", name, output) in index:
                for port in inputs:
                    if ("in", name, port) in index:
                        successors[index[("in", name, port)]].append(index[("out", name, output)])
    component = _components(len(nodes), successors)
    members: dict[int, list[int]] = {}
    for node, c in enumerate(component):
        members.setdefault(c, []).append(node)
    before: dict[int, set[int]] = {c: set() for c in members}
    for node, following in enumerate(successors):
        for other in following:
            if component[other] != component[node]:
                before[component[other]].add(component[node])
    looped = {c for c, m in members.items() if len(m) > 1}

    def key(c: int, current: str | None) -> tuple:
        kind, instance, port = nodes[min(members[c], key=lambda n: (rank[nodes[n][1]], nodes[n][0] == "out", n))]
        return (c in looped, instance != current, rank[instance], kind == "out", index[(kind, instance, port)])

    steps: list[Any] = []
    done: set[int] = set()
    current = None
    while len(done) < len(members):
        ready = [c for c in members if c not in done and before[c] <= done]
        chosen = min(ready, key=lambda c: key(c, current))
        done.add(chosen)
        if chosen in looped:
            inner = _cycle_order(members[chosen], successors, component, nodes)
            steps.append(
                Loop(
                    tuple(_visits([nodes[n] for n in inner])),
                    _loop_text(members[chosen], successors, component, nodes),
                    tuple(dict.fromkeys(nodes[n][1] for n in inner)),
                )
            )
            current = None
        else:
            (node,) = members[chosen]
            steps.append(nodes[node])
            current = nodes[node][1]
    merged: list[Step] = []
    run: list[tuple[str, str, str]] = []
    for step in steps + [None]:
        if isinstance(step, tuple) and (not run or run[-1][1] == step[1]):
            run.append(step)
            continue
        if run:
            merged += _visits(run)
        run = [step] if isinstance(step, tuple) else []
        if isinstance(step, Loop):
            merged.append(step)
    return _arrays_whole(merged, slaves)


def order_of(steps: list[Step], slaves: dict[str, Slave]) -> list[str]:
    """The instances in the order they are first visited (then those never visited), for instantiation and
    stepping."""
    seen = [v.instance for step in steps for v in (step.visits if isinstance(step, Loop) else (step,))]
    return list(dict.fromkeys(seen + list(slaves)))


def parts(steps: list[Step]) -> dict[str, tuple[list[list[str]], list[list[str]]]]:
    """Per instance, the inputs and the outputs of each of its visits, in visit order (a channel each)."""
    found: dict[str, tuple[list[list[str]], list[list[str]]]] = {}
    for step in steps:
        for visit in step.visits if isinstance(step, Loop) else (step,):
            inputs, outputs = found.setdefault(visit.instance, ([], []))
            if visit.inputs:
                inputs.append(list(visit.inputs))
            if visit.outputs:
                outputs.append(list(visit.outputs))
    return found


def _arrays_whole(steps: list[Step], slaves: dict[str, Slave]) -> list[Step]:
    """An FMI 3.0 array input's elements set in one visit, the last that sets any of them: fmi3Set takes the whole
    variable, so a visit setting some would set the others from values not yet known. None is read too late by that:
    an output that depends on the array depends on every element, so it is read after the last is set."""

    def visits_of(step: Step) -> tuple[Visit, ...]:
        return step.visits if isinstance(step, Loop) else (step,)

    last: dict[tuple[str, str], int] = {}
    flat = [visit for step in steps for visit in visits_of(step)]
    for number, visit in enumerate(flat):
        for port in visit.inputs:
            array = slaves[visit.instance].ports[port].array
            if array is not None:
                last[(visit.instance, array)] = number
    if not last:
        return steps
    moved: dict[int, list[str]] = {}
    kept: list[Visit] = []
    for number, visit in enumerate(flat):
        stay: list[str] = []
        for port in visit.inputs:
            array = slaves[visit.instance].ports[port].array
            target = number if array is None else last[(visit.instance, array)]
            (stay if target == number else moved.setdefault(target, [])).append(port)
        kept.append(Visit(visit.instance, tuple(stay), visit.outputs))
    kept = [
        Visit(v.instance, tuple(dict.fromkeys(moved.get(n, []) + list(v.inputs))), v.outputs)
        for n, v in enumerate(kept)
    ]
    rebuilt: list[Step] = []
    position = 0
    for step in steps:
        count = len(visits_of(step))
        own = [v for v in kept[position : position + count] if v.inputs or v.outputs]
        position += count
        if isinstance(step, Loop):
            rebuilt.append(Loop(tuple(own), step.text, step.instances))
        else:
            rebuilt += own
    return rebuilt


def _visits(run: list[tuple[str, str, str]]) -> list[Visit]:
    """Consecutive reads and writes as visits, one per run of one instance (its sets first: an output read before
    one of them in the run does not depend on it)."""
    visits: list[Visit] = []
    for kind, instance, port in run:
        if not visits or visits[-1].instance != instance:
            visits.append(Visit(instance, (), ()))
        last = visits[-1]
        visits[-1] = Visit(
            instance, last.inputs + ((port,) if kind == "in" else ()), last.outputs + ((port,) if kind == "out" else ())
        )
    return visits


def _components(n: int, successors: list[list[int]]) -> list[int]:
    """Tarjan's strongly connected components, iteratively: each node's component number."""
    number, low, on_stack, component = [-1] * n, [0] * n, [False] * n, [-1] * n
    stack: list[int] = []
    counter = found = 0
    for root in range(n):
        if number[root] >= 0:
            continue
        work = [(root, 0)]
        while work:
            node, child = work.pop()
            if child == 0:
                number[node] = low[node] = counter
                counter += 1
                stack.append(node)
                on_stack[node] = True
            if child < len(successors[node]):
                work.append((node, child + 1))
                other = successors[node][child]
                if number[other] < 0:
                    work.append((other, 0))
                elif on_stack[other]:
                    low[node] = min(low[node], number[other])
                continue
            if work and work[-1][0] != node:  # back in the parent: carry the low link up
                parent = work[-1][0]
                low[parent] = min(low[parent], low[node])
            if low[node] == number[node]:
                while True:
                    other = stack.pop()
                    on_stack[other] = False
                    component[other] = found
                    if other == node:
                        break
                found += 1
    return component


def _cycle_order(
    members: list[int], successors: list[list[int]], component: list[int], nodes: list[tuple[str, str, str]]
) -> list[int]:
    """A loop's reads and writes in the order of a depth-first walk from its first input (the edges that close
    the loop are the ones iterated)."""
    inside = set(members)
    start = min((n for n in members if nodes[n][0] == "in"), default=min(members))
    seen, post = set(), []
    work = [(start, iter(successors[start]))]
    seen.add(start)
    while work:
        node, following = work[-1]
        for other in following:
            if other in inside and other not in seen:
                seen.add(other)
                work.append((other, iter(successors[other])))
                break
        else:
            work.pop()
            post.append(node)
    rest = [n for n in members if n not in seen]  # reachable only through others: after them
    return post[::-1] + rest


def _loop_text(
    members: list[int], successors: list[list[int]], component: list[int], nodes: list[tuple[str, str, str]]
) -> str:
    """The connections of one shortest cycle through the loop's first output, 'a.y -> b.u, b.y -> a.u'."""
    inside = set(members)
    start = min(n for n in members if nodes[n][0] == "out")
    came: dict[int, int] = {}
    frontier, seen = [start], {start}
    while frontier and start not in came:
        following = []
        for node in frontier:
            for other in successors[node]:
                if other in inside and (other not in seen or other == start) and other not in came:
                    came[other] = node
                    seen.add(other)
                    following.append(other)
        frontier = following
    back, node = [], came[start]
    while node != start:
        back.append(node)
        node = came[node]
    path = [start] + back[::-1]
    pairs = [(path[i], path[i + 1]) for i in range(len(path) - 1)] + [(path[-1], start)]
    return ", ".join(
        f"{nodes[a][1]}.{nodes[a][2]} -> {nodes[b][1]}.{nodes[b][2]}" for a, b in pairs if nodes[a][0] == "out"
    )
