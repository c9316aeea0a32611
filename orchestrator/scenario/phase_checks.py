"""A scenario's phases checked once every field is valid: their list and their files, a simulate phase's runs,
stop, events, parameters and network, a fit phase's data, inputs and target."""

from __future__ import annotations

import re
from pathlib import Path

from orchestrator.core import limits as limit_values
from orchestrator.errors import quote, suggest
from orchestrator.scenario import declaration as declared
from orchestrator.scenario import events as scenario_events
from orchestrator.scenario.types import (
    LIMB_FIT_INPUTS,
    FitPhase,
    Phase,
    Run,
    ScenarioLimits,
    SimulatePhase,
    run_file_stem,
    steps_between,
)
from orchestrator.scenario.where import Where, parameters, signal
from orchestrator.storage.names import name_problem, resolved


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
