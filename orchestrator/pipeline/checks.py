"""What a scenario is checked for before anything runs or is written: every system set up once, the metrics'
signals, the network and trajectory files each run reads."""

from __future__ import annotations

from pathlib import Path
from typing import Any

from components.limb_model import load_estimator_model
from components.rbf import NetworkFileError
from orchestrator.core import limits
from orchestrator.core.master import Master, SetupError, System
from orchestrator.errors import InputError
from orchestrator.pipeline.local import Local
from orchestrator.pipeline.plan import fmu_files, planned_networks, systems
from orchestrator.scenario.types import Scenario, Signal, SimulatePhase
from orchestrator.storage.names import resolved


def check(
    scenario: Scenario, out: Path, build: bool = True, local: Local | None = None
) -> list[tuple[tuple[SimulatePhase, str, System], Master]]:
    """Every simulation the scenario will run, with its master built (all checks, nothing run, nothing written);
    every problem found. ``local``: the scenario's snapshot as it runs here (its FMUs, its files' copies), checked
    in its stead, with the user's paths in what is said."""
    if local is not None:
        try:
            return _check(local.scenario, out, local.fmus, local.interfaces)
        except InputError as error:
            raise local.user_error(error) from None
    return _check(scenario, out, fmu_files(scenario, build), None)


def _check(
    scenario: Scenario, out: Path, files: dict[str, Path], interfaces: dict[str, Path] | None
) -> list[tuple[tuple[SimulatePhase, str, System], Master]]:
    checked, problems = [], []
    networks = planned_networks(scenario, out)
    planned = {path for path, _ in networks.values()}
    for entry in systems(scenario, files, networks, interfaces=interfaces):
        system = entry[2]
        try:
            checked.append((entry, Master(system)))
            _check_network_files(system, planned)
            _check_trajectory_files(system)
            _check_trajectories(system, {name for name, ref in scenario.fmus.items() if ref.component in HUMANS})
        except SetupError as error:
            problems += error.problems
    if checked and scenario.metrics is not None:
        problems += _metrics_problems(scenario.metrics, checked[0][1])
    if problems:  # the same wiring fault in every run is said once
        raise SetupError(
            [p if p.startswith(str(scenario.path)) else f"{scenario.path}: {p}" for p in dict.fromkeys(problems)]
        )
    return checked


def _metrics_problems(metrics: Any, master: Master) -> list[str]:
    """The metrics read Real signals: a force, a position, an intention of another FMI type is refused."""
    problems = []
    for key in ("force", "position", "velocity", "intention", "estimate", "outside"):
        signal = getattr(metrics, key)
        slave = master.instances.get(signal.instance) if signal is not None else None
        port = slave.ports.get(signal.variable) if slave is not None else None
        if port is not None and port.type != "Real":
            problems.append(f"metrics.{key}: {signal} is {port.type}; the metrics read Real signals")
    return problems


def _check_network_files(system: System, planned: set[Path]) -> None:
    """A network file given as a parameter must exist, load, and be trained for the inputs it is given."""
    for instance, values in system.parameters.items():
        network = values.get("network_file")
        if not isinstance(network, str) or not network or resolved(network) in planned:
            continue
        inputs = values.get("inputs")
        expect = tuple(i.strip() for i in inputs.split(",")) if isinstance(inputs, str) else None
        where = f"parameters of '{instance}': network_file"
        _check_size(Path(network), where)
        try:
            model = load_estimator_model(network)
            if expect is not None and model.input_names != expect:
                raise NetworkFileError(
                    f"{network}: network trained for inputs {list(model.input_names)}, but the "
                    f"estimator is configured for {list(expect)}"
                )
        except NetworkFileError as error:
            raise SetupError([f"{where}: {error}"]) from None


#: this project's components whose ``trajectory`` names an intention (components.intentions.TRAJECTORIES)
HUMANS = ("human", "human_full")


def _check_trajectories(system: System, humans: set[str]) -> None:
    """A human's ``trajectory``, as the run starts and as its events set it, names an intention the limb has (a
    wrong one would stop the run where it is built, or where the event switches to it, after whatever ran before);
    'table', from the start or switched to, needs its table (trajectory_file is fixed): every problem, each once."""
    from components.intentions import TRAJECTORIES

    problems = []
    for instance in sorted(humans):
        values = system.parameters.get(instance, {})
        said = [(f"parameters of '{instance}': trajectory", values.get("trajectory", "sines"))]
        said += [
            (event.field, event.value)
            for event in system.events
            if event.kind == "set" and event.target == Signal(instance, "trajectory")
        ]
        for where, kind in said:
            if kind not in TRAJECTORIES:
                problems.append(
                    f"{where}: {kind!r} is not an intention of '{instance}' (one of {', '.join(TRAJECTORIES)})"
                )
            elif kind == "table" and not values.get("trajectory_file"):
                problems.append(
                    f"{where}: 'table' reads its intention from a CSV file: give {instance}'s trajectory_file"
                )
        # a table from the start is read by _check_trajectory_files; one only switched to, here
        switched_to_table = any(kind == "table" for _, kind in said[1:]) and said[0][1] != "table"
        if switched_to_table and values.get("trajectory_file"):
            try:
                _check_table(instance, values["trajectory_file"])
            except SetupError as error:
                problems += error.problems
    if problems:
        raise SetupError(list(dict.fromkeys(problems)))


def _check_trajectory_files(system: System) -> None:
    """A human that reads its intention from a table ('trajectory: table') must find a readable table.

    A relative path is taken from the working directory, as the human FMU takes it (after its own resources)."""
    for instance, values in system.parameters.items():
        if values.get("trajectory") != "table":
            continue
        where = f"parameters of '{instance}': trajectory_file"
        table = values.get("trajectory_file")
        if not isinstance(table, str) or not table:
            raise SetupError([f"{where}: missing: trajectory 'table' reads its intention from a CSV file"])
        _check_table(instance, table)


def _check_table(instance: str, table: str) -> None:
    """The table a human reads its intention from exists, is not too large, and is a trajectory."""
    from components.human import TableTrajectory

    where = f"parameters of '{instance}': trajectory_file"
    path = Path(table)
    if not path.is_absolute() and not path.exists():
        raise SetupError(
            [f"{where}: {table} not found (a relative path is taken from the working directory {Path.cwd()})"]
        )
    _check_size(path, where)
    try:
        TableTrajectory.from_csv(path)
    except ValueError as error:
        raise SetupError([f"{where}: {error}"]) from None


def _check_size(path: Path, where: str) -> None:
    try:
        if path.is_dir():
            raise SetupError([f"{where}: {path} is a folder, not a file"])
        size = path.stat().st_size if path.exists() else 0
    except OSError as error:
        raise SetupError([f"{where}: {path}: cannot read it ({error.strerror or error})"]) from None
    if size > limits.MAX_DATA_BYTES:
        raise SetupError(
            [
                f"{where}: {path} is {size / 2**20:.0f} MiB, more than the {limits.MAX_DATA_BYTES >> 20} MiB "
                "a data file may have"
            ]
        )
