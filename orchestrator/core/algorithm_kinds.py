"""The master's algorithms, by name: what each one decides about an exchange at a communication point. A new
algorithm is an :class:`Algorithm` named in :data:`ALGORITHMS` (:mod:`orchestrator.core.algorithms` builds the
exchange from it; the scenario's ``algorithm`` key offers every name here). Light on purpose: the scenario layer
reads the names without loading fmpy."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Callable

#: one instance's operations of one direction, as the exchange runs them
Operations = list[Any]


def _gauss_seidel(
    order: list[str], sets: dict[str, Operations], gets: dict[str, Operations], again: Operations
) -> Operations:
    return [op for name in order for op in sets[name] + gets[name]] + again


def _jacobi(
    order: list[str], sets: dict[str, Operations], gets: dict[str, Operations], again: Operations
) -> Operations:
    return [op for name in order for op in gets[name]] + [op for name in order for op in sets[name]]


@dataclass(frozen=True)
class Algorithm:
    """An algorithm of the master."""

    name: str
    #: every output is read before any input is set: one step of delay on each feedthrough connection, and no
    #: algebraic loop within a step to solve
    reads_first: bool
    #: an input whose source is visited at or after it is set again once every output is known (the loop back to a
    #: state-like FMU)
    sets_again: bool
    #: the exchange's operations in the algorithm's order, from each instance's sets and gets (in the order of the
    #: instances) and the inputs set again
    arrange: Callable[[list[str], dict[str, Operations], dict[str, Operations], Operations], Operations]
    #: what a refused algebraic loop's message tells the user to do
    loop_fix: str


ALGORITHMS: dict[str, Algorithm] = {
    "gauss-seidel": Algorithm(
        "gauss-seidel",
        reads_first=False,
        sets_again=True,
        arrange=_gauss_seidel,
        loop_fix="give algebraic_loops to solve it, or 'order' to break it (the loop's first FMU in the order then "
        "reads the others' outputs one step late)",
    ),
    "jacobi": Algorithm(
        "jacobi",
        reads_first=True,
        sets_again=False,
        arrange=_jacobi,
        loop_fix="give 'order' to run it with jacobi's one step of delay on each connection, or gauss-seidel with "
        "algebraic_loops to solve it",
    ),
}
#: their names, as a scenario's ``algorithm`` takes them
NAMES = tuple(ALGORITHMS)


def loops_unused(algorithm: str, order: Any, loops: Any) -> str | None:
    """Why ``algebraic_loops`` (``loops``: an :class:`~orchestrator.core.system_types.AlgebraicLoops` or None) would
    do nothing beside the other settings (said, not ignored); None when it works."""
    if loops is None:
        return None
    kind = ALGORITHMS.get(algorithm)
    if kind is not None and kind.reads_first:
        return (
            f"{algorithm} reads every output before it sets any input, so it has no algebraic loop to solve; "
            "give algorithm gauss-seidel, or leave algebraic_loops out"
        )
    if order:
        return (
            "'order' breaks each loop with one step of delay, so none is left to solve; give one or the other "
            "(without 'order' the master orders the exchange output by output)"
        )
    return None
