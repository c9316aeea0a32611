"""What a scenario's declaration cannot say field by field, checked once every field is valid, and the dataclasses
of :mod:`orchestrator.scenario.types` made from it: the instances a connection, a signal or a phase names, the
phases an earlier one must be, the time grid and its limits, the metrics window inside its runs, what must be
recorded, the network files."""

from __future__ import annotations

import re
from pathlib import Path

from orchestrator.core.pacing import RealTime
from orchestrator.errors import quote, suggest
from orchestrator.scenario import declaration as declared
from orchestrator.scenario import events as scenario_events
from orchestrator.scenario.phase_checks import phase_list
from orchestrator.scenario.types import (
    COMPONENTS,
    FIGURES,
    AlgebraicLoops,
    Connection,
    FitPhase,
    FmuRef,
    Integration,
    MetricsSpec,
    Phase,
    Report,
    Scenario,
    ScenarioLimits,
    Signal,
    SimulatePhase,
    loops_unused,
    steps_between,
)
from orchestrator.scenario.where import Where, known, parameters, signal  # noqa: F401 - the checks' names, here too
from orchestrator.storage.names import resolved

_CONNECTION = re.compile(
    r"^\s*(?P<src>[A-Za-z_][A-Za-z0-9_]*)\.(?P<out>\S+)\s*->\s*(?P<dst>[A-Za-z_][A-Za-z0-9_]*)\."
    r"(?P<inp>\S+)\s*$"
)


def scenario(spec: declared.ScenarioFile, where: Where) -> Scenario:
    """The :class:`Scenario` of a declared scenario file, or the first problem as a :class:`ScenarioError`."""
    limits = ScenarioLimits(**spec.limits.model_dump()) if spec.limits is not None else ScenarioLimits()
    if spec.stop <= spec.start:
        raise where.fail("stop", f"must be after start ({spec.start:g}), not {spec.stop:g}")
    try:
        steps = steps_between(spec.start, spec.stop, spec.step, limits.max_steps)
    except ValueError as error:
        raise where.fail("step", str(error)) from None
    fmus = {instance: fmu(ref, f"fmus.{instance}", where) for instance, ref in spec.fmus.items()}
    order = None
    if spec.order is not None:
        for i, instance in enumerate(spec.order):
            if instance not in fmus:
                raise where.fail(
                    f"order[{i + 1}]",
                    f"must be one of {', '.join(fmus)}, not {quote(instance)}{suggest(instance, list(fmus))}",
                )
        order = tuple(spec.order)
        if sorted(order) != sorted(fmus):
            raise where.fail("order", f"must name every instance exactly once: {', '.join(fmus)}")
    connections = tuple(connection(text, i, fmus, where) for i, text in enumerate(spec.connections))
    record = tuple(signal(text) for text in spec.record)
    for i, recorded in enumerate(record):
        known(recorded.instance, fmus, f"record[{i + 1}]", where)
    phases = phase_list(spec.phases, fmus, spec, limits, where)
    longest = max(
        [steps]
        + [
            steps_between(spec.start, p.stop, spec.step)
            for p in phases
            if isinstance(p, SimulatePhase) and p.stop is not None
        ]
    )
    if spec.record_every > longest:
        raise where.fail(
            "record_every", f"must be at most the steps of the longest run ({longest}), not {spec.record_every}"
        )
    values = (longest // spec.record_every + 1) * len(record)
    if values > limits.max_recorded_values:
        raise where.fail(
            "record",
            f"{len(record)} signals every {spec.record_every} step(s) over {longest} steps are "
            f"{values:.3g} values per run, more than the limit "
            f"{limits.max_recorded_values:.3g} (limits.max_recorded_values)",
        )
    metrics = metrics_spec(spec.metrics, fmus, spec.start, spec.stop, where) if spec.metrics is not None else None
    report = report_spec(spec.report, phases, where)
    check_timing(phases, metrics, report, spec.start, spec.stop, where)
    check_recorded(phases, metrics, record, where)
    if (report.impedance or report.proposed or report.cases) and metrics is None:
        raise where.fail("metrics", "missing: the report compares phases, so the metrics must name their signals")
    loops = AlgebraicLoops(**spec.algebraic_loops.model_dump()) if spec.algebraic_loops is not None else None
    unused = loops_unused(spec.algorithm, order, loops)
    if unused:
        raise where.fail("algebraic_loops", unused)
    scheduled = scenario_events.events(spec.events, fmus, spec.start, spec.stop, where.path)
    scenario_events.within_phase_stops(scheduled, phases, where.path)
    realtime = RealTime(spec.realtime.factor, spec.realtime.strict) if spec.realtime is not None else None
    return Scenario(
        where.path,
        spec.name,
        spec.step,
        spec.start,
        spec.stop,
        spec.algorithm,
        order,
        fmus,
        connections,
        record,
        spec.record_every,
        metrics,
        phases,
        report,
        spec.description,
        where.sources,
        limits,
        where.results,
        algebraic_loops=loops,
        events=scheduled,
        realtime=realtime,
    )


def fmu(ref: declared.Fmu, field_name: str, where: Where) -> FmuRef:
    if (ref.component is None) == (ref.path is None):
        raise where.fail(field_name, "give exactly one of 'component' (one of this project's FMUs) or 'path'")
    path = resolved(where.path.parent / ref.path) if ref.path is not None else None
    interface: str | Path | None = ref.interface
    if interface is not None and interface not in COMPONENTS:
        if not interface.endswith(".fmu"):
            raise where.fail(
                f"{field_name}.interface",
                f"must be one of {', '.join(COMPONENTS)} or an FMU path, not "
                f"{quote(interface)}{suggest(interface, COMPONENTS)}",
            )
        interface = resolved(where.path.parent / interface)
    if ref.fmi is not None and ref.component is None:
        raise where.fail(
            f"{field_name}.fmi",
            "names the FMI version a component is built for; an FMU file says its "
            "own (its model description's fmiVersion)",
        )
    integration = None
    if ref.solver is not None:
        if ref.run_as == "co-simulation":
            raise where.fail(f"{field_name}.solver", "integrates a Model Exchange FMU; this one runs as co-simulation")
        solver = ref.solver
        for key in ("tolerance", "max_step") if solver.method == "euler" else ("step",):
            if getattr(solver, key) is not None:
                raise where.fail(
                    f"{field_name}.solver.{key}",
                    f"is not a setting of {solver.method} (euler takes step; cvode takes tolerance and max_step)",
                )
        integration = Integration(solver.method, solver.step, solver.tolerance, solver.max_step)
    return FmuRef(ref.component, path, dict(ref.parameters or {}), interface, ref.run_as, integration, ref.fmi or 2)


def connection(text: str, index: int, fmus: dict, where: Where) -> Connection:
    match = _CONNECTION.fullmatch(text)
    if match is None:  # what the declaration's engine took and Python's does not (a control character as a space)
        raise where.fail(f"connections[{index + 1}]", f"must read 'source.output -> target.input', not {quote(text)}")
    for key in ("src", "dst"):
        known(match[key], fmus, f"connections[{index + 1}]", where, text)
    return Connection(Signal(match["src"], match["out"]), Signal(match["dst"], match["inp"]), text.strip())


#: the metrics' signals, in the order they are checked
METRIC_SIGNALS = ("force", "position", "velocity", "intention", "estimate", "outside")


def metrics_spec(spec: declared.Metrics, fmus: dict, start: float, stop: float, where: Where) -> MetricsSpec:
    window = spec.window or ([start + 5.0, stop] if stop - start > 5.0 else [start, stop])
    t0, t1 = window
    if not t0 < t1:
        raise where.fail("metrics.window", f"t0 must be before t1, got [{t0:g}, {t1:g}]")
    signals = {key: signal(getattr(spec, key)) for key in METRIC_SIGNALS if getattr(spec, key) is not None}
    for key, named in signals.items():
        known(named.instance, fmus, f"metrics.{key}", where)
    safety = spec.safety or declared.Safety()
    return MetricsSpec(
        (t0, t1),
        signals["force"],
        signals["position"],
        signals["velocity"],
        signals["intention"],
        signals.get("estimate"),
        spec.omega,
        signals.get("outside"),
        safety.max_force,
        safety.max_power,
    )


def report_spec(spec: declared.Report | None, phases: tuple[Phase, ...], where: Where) -> Report:
    if spec is None:
        return Report(None, None, None, {})
    simulations = [p.name for p in phases if isinstance(p, SimulatePhase)]

    def simulated(name: str | None, field_name: str) -> None:
        if name is not None and name not in simulations:
            raise where.fail(field_name, f"no simulate phase {quote(name)}{suggest(name, simulations)}")

    for key in ("impedance", "proposed", "proposed_adaptive"):
        simulated(getattr(spec, key), f"report.{key}")
    for case, pair in (spec.cases or {}).items():
        simulated(pair.impedance, f"report.cases.{case}.impedance")
        simulated(pair.proposed, f"report.cases.{case}.proposed")
    cases = {case: (pair.impedance, pair.proposed) for case, pair in (spec.cases or {}).items()}
    drawn: dict[str, str] = {}
    for kind, (default, _) in FIGURES.items():
        name = (spec.figures or {}).get(kind) or default
        if name in drawn:
            raise where.fail(
                f"report.figures.{kind}", f"{quote(name)} is also the file of {drawn[name]}: each figure needs its own"
            )
        drawn[name] = kind
    return Report(
        spec.impedance,
        spec.proposed,
        spec.proposed_adaptive,
        dict(spec.figures or {}),
        dict(spec.paper_figures or {}),
        cases,
    )


def check_timing(
    phases: tuple, metrics: MetricsSpec | None, report: Report, start: float, stop: float, where: Where
) -> None:
    """The metrics window inside the runs it measures, and a fit's ``skip`` shorter than every run it trains on."""
    ends = {p.name: (p.stop if p.stop is not None else stop) for p in phases if isinstance(p, SimulatePhase)}
    if metrics is not None:
        t0, t1 = metrics.window
        measured = [report.impedance, report.proposed, report.proposed_adaptive]
        for name in measured + [phase for pair in report.cases.values() for phase in pair]:
            if name is not None and not (start <= t0 and t1 <= ends[name] + 1e-9 * max(1.0, abs(ends[name]))):
                raise where.fail(
                    "metrics.window",
                    f"[{t0:g}, {t1:g}] s is not inside the runs of phase {quote(name)} ({start:g} to {ends[name]:g} s)",
                )
    for phase in phases:
        if isinstance(phase, FitPhase):
            for data in phase.data:
                length = ends[data] - start
                if phase.skip >= length:
                    raise where.fail(
                        f"phases.{phase.name}.skip",
                        f"{phase.skip:g} s leaves nothing of the {length:g} s runs of phase {quote(data)}",
                    )


def check_recorded(phases: tuple, metrics: MetricsSpec | None, record: tuple[Signal, ...], where: Where) -> None:
    """Every signal a fit or the metrics read must be recorded."""
    recorded = {str(s) for s in record}
    for phase in phases:
        if isinstance(phase, FitPhase):
            for key, needed in phase.signals:
                if str(needed) not in recorded:
                    raise where.fail(f"phases.{phase.name}.{key}", f"{needed} is not recorded: add it to 'record'")
    for key in METRIC_SIGNALS if metrics is not None else ():
        needed = getattr(metrics, key)
        if needed is not None and str(needed) not in recorded:
            raise where.fail(f"metrics.{key}", f"{needed} is not recorded: add it to 'record'")
