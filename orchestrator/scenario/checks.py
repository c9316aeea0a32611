"""What a scenario's declaration cannot say field by field, checked once every field is valid, and the dataclasses
of :mod:`orchestrator.scenario.types` made from it: the instances a connection, a signal or a phase names, the
phases an earlier one must be, the time grid and its limits, the metrics window inside its runs, what must be
recorded, the network files."""

from __future__ import annotations

import re
from dataclasses import dataclass
from pathlib import Path

from orchestrator.core import limits as limit_values
from orchestrator.core.pacing import RealTime
from orchestrator.errors import quote
from orchestrator.scenario import declaration as declared
from orchestrator.scenario import events as scenario_events
from orchestrator.scenario.errors import ScenarioError, suggest
from orchestrator.scenario.types import (
    COMPONENTS,
    FIGURES,
    LIMB_FIT_INPUTS,
    AlgebraicLoops,
    Connection,
    FitPhase,
    FmuRef,
    Integration,
    MetricsSpec,
    Phase,
    Report,
    Run,
    Scenario,
    ScenarioLimits,
    Signal,
    SimulatePhase,
    loops_unused,
    run_file_stem,
    steps_between,
)
from orchestrator.storage.names import name_problem, resolved

_CONNECTION = re.compile(
    r"^\s*(?P<src>[A-Za-z_][A-Za-z0-9_]*)\.(?P<out>\S+)\s*->\s*(?P<dst>[A-Za-z_][A-Za-z0-9_]*)\."
    r"(?P<inp>\S+)\s*$"
)


@dataclass(frozen=True)
class Where:
    """The file a scenario came from, the files it extends, and the results root its SCENARIO/FIT names are in."""

    path: Path
    sources: tuple[Path, ...]
    results: Path

    def fail(self, field_name: str, message: str) -> ScenarioError:
        return ScenarioError(self.path, field_name, message)


def signal(text: str) -> Signal:
    instance, variable = text.split(".", 1)
    return Signal(instance, variable)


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


def known(instance: str, fmus: dict, field_name: str, where: Where, text: str = "") -> None:
    """``instance`` must be one of the scenario's FMU instances (``text``: the connection it is named in)."""
    if instance not in fmus:
        said = f"{quote(text)}: " if text else ""
        raise where.fail(field_name, f"{said}no FMU instance {quote(instance)}{suggest(instance, list(fmus))}")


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


def parameters(layer: dict | None, field_name: str, fmus: dict, where: Where) -> dict[str, dict]:
    """A phase's or a run's ``{instance: {variable: value}}``, each instance one of the scenario's."""
    for instance in layer or {}:
        if instance not in fmus:
            raise where.fail(f"{field_name}.{instance}", f"no such FMU instance{suggest(instance[:100], list(fmus))}")
    return {instance: dict(values or {}) for instance, values in (layer or {}).items()}


def phase_list(
    specs: list | None, fmus: dict, spec: declared.ScenarioFile, limits: ScenarioLimits, where: Where
) -> tuple[Phase, ...]:
    if specs is None:
        return (SimulatePhase("run", {}, (Run("", {}),), None, None, "estimator"),)
    made: dict[str, Phase] = {}
    for phase in specs:
        field_name = f"phases.{phase.name}"
        if phase.name in made:
            raise where.fail(field_name, "two phases have this name")
        if isinstance(phase, declared.FitPhase):
            made[phase.name] = fit(phase, field_name, made, where)
        else:
            made[phase.name] = simulate(phase, field_name, fmus, made, spec, limits, where)
    _one_file_each(tuple(made.values()), where)
    return tuple(made.values())


#: the files of the whole scenario in its results folder, beside its runs' and fits' own
SCENARIO_FILES = ("metrics.json", "index.html")


def _one_file_each(phases: tuple[Phase, ...], where: Where) -> None:
    """Every run and fit its own files: phase 'train-a' and run 'a' of phase 'train' would both write train-a.csv, a
    fit named 'train-a.meta' the run's train-a.meta.json, a fit named 'metrics' the scenario's metrics.json."""
    written: dict[str, str] = {name: "the scenario itself" for name in SCENARIO_FILES}
    for phase in phases:
        if isinstance(phase, FitPhase):
            files, who = (f"{phase.name}.npz", f"{phase.name}.json"), f"fit phase {quote(phase.name)}"
            owners = [(file, who) for file in files]
        else:
            owners = []
            for run in phase.runs:
                stem = run_file_stem(phase.name, run.name)
                who = (
                    f"run {quote(run.name)} of phase {quote(phase.name)}" if run.name else f"phase {quote(phase.name)}"
                )
                owners += [(f"{stem}.csv", who), (f"{stem}.meta.json", who)]
        for file, who in owners:
            if file in written:
                raise where.fail(
                    f"phases.{phase.name}", f"{who} would write {file}, as {written[file]} does: rename one"
                )
            written[file] = who


def simulate(
    phase: declared.SimulatePhase,
    field_name: str,
    fmus: dict,
    earlier: dict,
    spec: declared.ScenarioFile,
    limits: ScenarioLimits,
    where: Where,
) -> SimulatePhase:
    runs = [Run("", {})]
    if phase.runs is not None:
        runs = []
        for j, run in enumerate(phase.runs):
            if any(r.name == run.name for r in runs):
                raise where.fail(f"{field_name}.runs[{j + 1}]", f"two runs are named {quote(run.name)}")
            runs.append(
                Run(run.name, parameters(run.parameters, f"{field_name}.runs[{j + 1}].parameters", fmus, where))
            )
    if phase.stop is not None:
        if phase.stop <= spec.start:
            raise where.fail(f"{field_name}.stop", f"must be after start ({spec.start:g}), not {phase.stop:g}")
        try:
            steps_between(spec.start, phase.stop, spec.step, limits.max_steps)
        except ValueError as error:
            raise where.fail(f"{field_name}.stop", str(error)) from None
    network_from, network_file = phase.network_from, None
    if network_from is not None:
        if "/" in network_from:  # SCENARIO/FIT: what another scenario's fit wrote under the results root
            network_file, network_from = network_of(network_from, f"{field_name}.network_from", where), None
        elif not isinstance(earlier.get(network_from), FitPhase):
            fits = [n for n, p in earlier.items() if isinstance(p, FitPhase)]
            raise where.fail(
                f"{field_name}.network_from",
                f"no earlier fit phase {quote(network_from)} gives a "
                f"network{suggest(network_from, fits)}; or name another "
                "scenario's fit as SCENARIO/FIT",
            )
    if phase.network is not None:
        if phase.network_from is not None:
            raise where.fail(f"{field_name}.network", "give either 'network' (a file) or 'network_from' (a fit phase)")
        network_file = resolved(where.path.parent / phase.network)
        check_network(network_file, f"{field_name}.network", where)
    instance = phase.network_instance
    if (network_from is not None or network_file is not None) and instance not in fmus:
        raise where.fail(
            f"{field_name}.network_instance", f"no FMU instance {quote(instance)}{suggest(instance, list(fmus))}"
        )
    own = (
        None
        if phase.events is None
        else scenario_events.events(
            phase.events,
            fmus,
            spec.start,
            phase.stop if phase.stop is not None else spec.stop,
            where.path,
            f"{field_name}.events",
        )
    )
    return SimulatePhase(
        phase.name,
        parameters(phase.parameters, f"{field_name}.parameters", fmus, where),
        tuple(runs),
        phase.stop,
        network_from,
        instance,
        network_file,
        own,
    )


def check_network(path: Path, field_name: str, where: Where) -> None:
    from components.limb_model import load_estimator_model
    from components.rbf import NetworkFileError

    try:
        load_estimator_model(path)
    except NetworkFileError as error:
        raise where.fail(field_name, str(error)) from None


def network_of(reference: str, field_name: str, where: Where) -> Path:
    """``SCENARIO/FIT``: the network the fit phase FIT of the scenario named SCENARIO wrote into its results folder
    under the results root; a missing one says which scenario makes it and where it was looked for."""
    scenario_name, _, fit_name = reference.partition("/")
    for part in (scenario_name, fit_name):
        if name_problem(part) or "/" in fit_name:
            raise where.fail(
                field_name, f"must be a fit phase of this scenario, or SCENARIO/FIT, not {quote(reference)}"
            )
    path = resolved(where.results / scenario_name / f"{fit_name}.npz")
    if not path.is_file():
        maker = scenario_named(scenario_name, where.path)
        how = f"run {maker} first" if maker else f"run the scenario named {quote(scenario_name)} first"
        raise where.fail(
            field_name,
            f"{how} (with the same --results): its fit phase {quote(fit_name)} writes the network this needs, {path}",
        )
    check_network(path, field_name, where)
    return path


def scenario_named(name: str, near: Path) -> Path | None:
    """A scenario file named ``name`` in the folders around ``near`` (its own, and up to two above), or None."""
    pattern = re.compile(rf"^name:\s*['\"]?{re.escape(name)}['\"]?\s*$", re.MULTILINE)
    folder = resolved(near).parent
    for root in (folder, folder.parent, folder.parent.parent):
        for candidate in sorted(root.glob("*.yaml")):
            try:
                if candidate.stat().st_size < limit_values.MAX_YAML_BYTES and pattern.search(candidate.read_text()):
                    return candidate
            except (OSError, UnicodeDecodeError):
                continue
    return None


def fit(phase: declared.FitPhase, field_name: str, earlier: dict, where: Where) -> FitPhase:
    for j, data in enumerate(phase.data):
        if not isinstance(earlier.get(data), SimulatePhase):
            simulations = [n for n, p in earlier.items() if isinstance(p, SimulatePhase)]
            raise where.fail(
                f"{field_name}.data[{j + 1}]", f"no earlier simulate phase {quote(data)}{suggest(data, simulations)}"
            )
    from components.rbf import KNOWN_INPUTS

    allowed = LIMB_FIT_INPUTS if phase.model == "limb" else KNOWN_INPUTS
    centres = phase.nodes_per_input ** (1 if phase.model == "limb" else len(phase.inputs))
    if centres > limit_values.MAX_RBF_CENTRES:
        raise where.fail(
            f"{field_name}.nodes_per_input",
            f"{phase.nodes_per_input} per input over "
            f"{len(phase.inputs)} inputs are {centres:.3g} Gaussians, "
            f"more than {limit_values.MAX_RBF_CENTRES:,}",
        )
    for key in phase.inputs:
        if key not in allowed:
            raise where.fail(f"{field_name}.inputs.{key}", f"unknown {phase.model} input{suggest(key, allowed)}")
    derivatives = None
    if phase.model == "limb":
        missing = [k for k in LIMB_FIT_INPUTS if k not in phase.inputs]
        if missing:
            raise where.fail(
                f"{field_name}.inputs",
                f"a limb fit needs the signals {', '.join(LIMB_FIT_INPUTS)}; missing {', '.join(missing)}",
            )
        if phase.target_derivatives is None:
            raise where.fail(
                f"{field_name}.target_derivatives",
                "a limb fit needs the intention's velocity and acceleration: [SIGNAL, SIGNAL]",
            )
        derivatives = tuple(signal(s) for s in phase.target_derivatives)
        if phase.method != "least_squares":
            raise where.fail(f"{field_name}.method", "a limb fit is one bounded least-squares solve: 'least_squares'")
    elif phase.target_derivatives is not None:
        raise where.fail(
            f"{field_name}.target_derivatives", "only a fit with 'model: limb' reads the intention's derivatives"
        )
    return FitPhase(
        phase.name,
        tuple(phase.data),
        {k: signal(v) for k, v in phase.inputs.items()},
        signal(phase.target),
        phase.nodes_per_input,
        phase.width_scale,
        phase.margin,
        phase.method,
        phase.ridge,
        phase.epochs,
        phase.target_mse,
        phase.decimate,
        phase.skip,
        phase.model,
        derivatives,
    )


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
