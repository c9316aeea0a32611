"""The systems a scenario's simulate phases run, planned from the scenario before anything runs: each run's
parameters (the phase's, the run's, a network's), the FMUs' options, the FMU file of each instance (this
project's built when missing) and the networks the fits will write."""

from __future__ import annotations

from pathlib import Path
from typing import Any

from components.limb_model import load_estimator_model
from orchestrator.core.structure import System
from orchestrator.errors import InputError
from orchestrator.scenario.types import FitPhase, Scenario, SimulatePhase
from orchestrator.storage.names import resolved


def run_parameters(
    scenario: Scenario, phase: SimulatePhase, overrides: dict, network: tuple[str, Path, tuple] | None
) -> dict[str, dict[str, Any]]:
    """The parameters of one run: the instances', then the phase's, then the run's, then the network it loads."""
    merged: dict[str, dict[str, Any]] = {name: dict(ref.parameters) for name, ref in scenario.fmus.items()}
    for layer in (phase.parameters, overrides):
        for instance, values in layer.items():
            merged.setdefault(instance, {}).update(values)
    if network is not None:
        instance, path, inputs = network
        merged.setdefault(instance, {}).update({"network_file": str(path), "inputs": ",".join(inputs)})
    return merged


def systems(
    scenario: Scenario,
    files: dict[str, Path],
    networks: dict[str, tuple[Path, tuple]],
    echo_log: bool = False,
    interfaces: dict[str, Path] | None = None,
) -> list[tuple[SimulatePhase, str, System]]:
    """Every simulation the scenario will run, as a :class:`System` (networks by the path their fit will write;
    ``interfaces``: the FMU each instance must match, else :func:`interface_files`)."""
    interfaces = interface_files(scenario) if interfaces is None else interfaces
    planned = []
    for phase in scenario.phases:
        if not isinstance(phase, SimulatePhase):
            continue
        network = None
        if phase.network_from is not None:
            path, inputs = networks[phase.network_from]
            network = (phase.network_instance, path, inputs)
        elif phase.network_file is not None:
            inputs = load_estimator_model(phase.network_file).input_names
            network = (phase.network_instance, phase.network_file, inputs)
        for run in phase.runs:
            system = System(
                fmus=files,
                connections=scenario.connections,
                parameters=run_parameters(scenario, phase, run.parameters, network),
                step=scenario.step,
                start=scenario.start,
                stop=phase.stop or scenario.stop,
                algorithm=scenario.algorithm,
                order=scenario.order,
                record=scenario.record,
                record_every=scenario.record_every,
                interfaces=interfaces,
                echo_log=echo_log,
                algebraic_loops=scenario.algebraic_loops,
                realtime=scenario.realtime,
                events=scenario.events if phase.events is None else phase.events,
                **fmu_options(scenario),
            )
            planned.append((phase, run.name, system))
    return planned


def fmu_options(scenario: Scenario) -> dict[str, Any]:
    """The System fields the scenario's fmus section and limits give: each FMU's interface and integrator, and
    the limits on FMU archives."""
    return {
        "run_as": {name: ref.run_as for name, ref in scenario.fmus.items() if ref.run_as is not None},
        "integration": {name: ref.integration for name, ref in scenario.fmus.items() if ref.integration is not None},
        "max_fmu_bytes": scenario.limits.max_fmu_bytes,
        "max_fmu_entries": scenario.limits.max_fmu_entries,
        "max_steps": scenario.limits.max_steps,
    }


def planned_networks(scenario: Scenario, out: Path) -> dict[str, tuple[Path, tuple]]:
    return {
        p.name: (resolved(Path(out) / f"{p.name}.npz"), p.estimator_inputs)
        for p in scenario.phases
        if isinstance(p, FitPhase)
    }


def fmu_files(scenario: Scenario, build: bool = True) -> dict[str, Path]:
    """The FMU file of each instance; this project's components are built (for the FMI version each names) when
    missing or out of date."""
    from fmus import build as fmu_build
    from fmus.binaries import BuildError

    wanted = sorted(
        {(ref.component, ref.fmi) for ref in scenario.fmus.values() if ref.component}
        | {(ref.interface, 2) for ref in scenario.fmus.values() if isinstance(ref.interface, str)}
    )
    built = {}
    try:
        for component, fmi in wanted:
            built[component, fmi] = (
                fmu_build.ensure_built([component], fmi=fmi)[component]
                if build
                else fmu_build.fmu_path(component, fmi=fmi)
            )
    except BuildError as error:
        raise InputError(f"{scenario.path}: fmus: this machine cannot build the FMUs: {error}") from None
    return {
        instance: built[ref.component, ref.fmi] if ref.component else ref.path
        for instance, ref in scenario.fmus.items()
    }


def interface_files(scenario: Scenario) -> dict[str, Path]:
    """The FMU each instance with an ``interface`` must match (built like the instances' own)."""
    from fmus import build as fmu_build

    return {
        instance: fmu_build.fmu_path(ref.interface) if isinstance(ref.interface, str) else ref.interface
        for instance, ref in scenario.fmus.items()
        if ref.interface is not None
    }
