"""A scenario's ``events`` as the master's :class:`~orchestrator.scenario.types.Event` list, with what the
declaration cannot say alone: the instance each names, its times inside the run, an interval that ends after it
begins, and no two overrides (or ramps) of one variable at once. What an FMU allows (an input, a tunable
parameter, a connected input to override) is checked once the FMUs are open (orchestrator.core.events)."""

from __future__ import annotations

from typing import Any

from orchestrator.errors import quote, suggest
from orchestrator.scenario.types import Event, Signal, SimulatePhase
from orchestrator.scenario.where import ScenarioError


def events(
    declared: list | None, fmus: dict, start: float, stop: float, path: Any, field: str = "events"
) -> tuple[Event, ...]:
    """One :class:`Event` per variable an event names, in the scenario's order; the first problem as a
    :class:`ScenarioError` naming ``events[k]`` (``field``: a phase's, ``phases.NAME.events``) and the variable."""
    found: list[Event] = []
    for k, spec in enumerate(declared or (), start=1):
        kind = next(key for key in ("set", "override", "ramp") if getattr(spec, key, None) is not None)
        begin = spec.at if kind == "set" else spec.start
        end = None if kind == "set" else spec.to
        where = f"{field}[{k}]"
        if not start <= begin < stop:
            key = "at" if kind == "set" else "from"
            raise ScenarioError(
                path,
                f"{where}.{key}",
                f"{begin:g} s is outside the run ({start:g} to {stop:g} s; an event needs a step after it)",
            )
        if end is not None and not begin < end <= stop:
            raise ScenarioError(
                path,
                f"{where}.to",
                f"must be after 'from' ({begin:g} s) and at most the stop ({stop:g} s), not {end:g}",
            )
        for text, value in getattr(spec, kind).items():
            instance, variable = text.split(".", 1)
            if instance not in fmus:
                raise ScenarioError(
                    path,
                    f"{where}.{kind}",
                    f"{quote(text)}: no FMU instance {quote(instance)}{suggest(instance, list(fmus))}",
                )
            value = list(value) if kind == "ramp" else value
            found.append(Event(kind, Signal(instance, variable), begin, end, value, f"{where}.{kind}.{text}"))
    _no_overlap(found, path)
    return tuple(found)


def _no_overlap(found: list[Event], path: Any) -> None:
    """Two overrides, or two ramps, of one variable over intervals that meet are refused: which would win is
    nowhere said."""
    for i, first in enumerate(found):
        for second in found[i + 1 :]:
            if (
                first.kind == second.kind != "set"
                and first.target == second.target
                and first.start < second.end
                and second.start < first.end
            ):
                raise ScenarioError(
                    path,
                    second.field,
                    f"[{second.start:g}, {second.end:g}) s overlaps {first.field.split(f'.{first.kind}.')[0]}'s "
                    f"[{first.start:g}, {first.end:g}) s {first.kind} of {first.target}",
                )


def within_phase_stops(scheduled: tuple[Event, ...], phases: tuple, path: Any) -> None:
    """The scenario's events apply to every simulate phase that has none of its own: one that begins (or ends)
    after such a phase's own, earlier stop would do nothing there without a word, so it is refused, naming the
    phase and what to do."""
    for phase in phases:
        if not isinstance(phase, SimulatePhase) or phase.events is not None or phase.stop is None:
            continue
        for event in scheduled:
            where = event.field.split(f".{event.kind}.")[0]
            if event.start >= phase.stop:
                key = "at" if event.kind == "set" else "from"
                late = f"{event.start:g} s is at or after"
            elif event.end is not None and event.end > phase.stop:
                key, late = "to", f"{event.end:g} s is after"
            else:
                continue
            raise ScenarioError(
                path,
                f"{where}.{key}",
                f"{late} the stop of phase {quote(phase.name)} ({phase.stop:g} s), so it would not happen there: "
                f"give the phase events of its own (phases[].events; [] for none)",
            )
