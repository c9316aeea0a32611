"""A run's meta.json: what ran (the scenario, the phase, the run, its parameters and inputs), what it gave
(complete or not, the fault) and the units of its columns."""

from __future__ import annotations

from typing import Any

from orchestrator.core.master import Master, RunResult, System
from orchestrator.pipeline.local import Local
from orchestrator.pipeline.plan import run_parameters
from orchestrator.scenario.types import SimulatePhase
from orchestrator.storage.outputs import OutputFolder
from orchestrator.storage.results import column_types, versions


def run_metadata(
    local: Local,
    phase: SimulatePhase,
    run_name: str,
    system: System,
    master: Master,
    result: RunResult,
    folder: OutputFolder,
) -> dict[str, Any]:
    """A run's meta.json: what it ran (the user's paths, the network as it will be found once the folder is in
    place), how far it got, its columns' units and types, and what made it (the snapshot's digests, the code)."""
    scenario, snapshot = local.scenario, local.snapshot
    parameters = _user_parameters(local, phase, run_name, system, folder)
    fmus = {name: str(snapshot.fmus.get(name, path)) for name, path in system.fmus.items()}
    return {
        "scenario": scenario.name,
        "scenario_file": str(scenario.path),
        "phase": phase.name,
        "run": run_name,
        "complete": result.complete,
        "fault": None if result.fault is None else str(result.fault),
        "start": system.start,
        "stop": system.stop,
        "step": system.step,
        "steps": result.steps,
        "recorded_until": float(result.time[-1]) if len(result.time) else None,
        "algorithm": system.algorithm,
        "order": master.order,
        "fmus": {
            name: {
                "file": path,
                "guid": master.instances[name].md.guid,
                "interface": master.instances[name].interface,
                "fmi_version": master.instances[name].md.fmiVersion,
            }
            for name, path in fmus.items()
        },
        "parameters": parameters,
        "connections": list(dict.fromkeys(c.text for c in system.connections)),  # an array's, once
        "unconnected_inputs": master.unconnected_inputs,
        **({"events": [event.record() for event in system.events]} if system.events else {}),
        **({"realtime": result.realtime} if result.realtime is not None else {}),
        "units": column_units(master, result.names),
        **column_types(result),
        "versions": versions(),
        "provenance": snapshot.record(),
    }


def _user_parameters(
    local: Local, phase: SimulatePhase, run_name: str, system: System, folder: OutputFolder
) -> dict[str, dict[str, Any]]:
    """A run's parameters as the user gave them: where the run was given a copy of a file from the store, the
    user's path from the snapshot's own scenario (never guessed back from the copy, which files of the same bytes
    share); a network the pipeline writes, where it is found once the folder is in place."""
    theirs = local.snapshot.scenario
    their_phase = next(p for p in theirs.phases if p.name == phase.name)
    their_run = next(r for r in their_phase.runs if r.name == run_name)
    given = run_parameters(theirs, their_phase, their_run.parameters, None)
    if their_phase.network_file is not None:
        given.setdefault(their_phase.network_instance, {})["network_file"] = str(their_phase.network_file)
    copies = set(local.originals)
    return {
        instance: {
            k: (
                given.get(instance, {}).get(k, v)
                if isinstance(v, str) and v in copies
                else folder.final(v)
                if isinstance(v, str)
                else v
            )
            for k, v in values.items()
        }
        for instance, values in system.parameters.items()
    }


def column_units(master: Master, names: list[str]) -> dict[str, str]:
    """The unit of each CSV column, from the FMUs' model descriptions: the variable's, else its declared type's
    ("1" where an FMU declares none)."""
    units = {"time": "s"}
    for name in names:
        instance, variable = name.split(".", 1)
        port = master.instances[instance].ports.get(variable)  # an FMI 3.0 array's element has the array's unit
        units[name] = port.unit if port is not None and port.unit else "1"
    return units
