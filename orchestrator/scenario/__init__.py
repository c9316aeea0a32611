"""Scenario files: YAML read with the safe loader, merged with the file they extend, validated into dataclasses.

A scenario names FMU instances (a component to build, or an FMU file), their parameters, the connections between
their ports, the time grid, the master algorithm, the signals to record, the metrics and the phases of the pipeline.
Every problem is a :class:`ScenarioError` that names the file and the field. See ``scenarios/README.md``.

The work is split by concern: :mod:`.reading` reads a file safely, :mod:`.merge` merges ``extends`` and sets
overrides, :mod:`.declaration` declares every field (the JSON Schema's source too, :mod:`.json_schema`),
:mod:`.checks` checks what a field cannot say alone, :mod:`.types` holds the dataclasses, and :mod:`.errors` says
every problem in one line; a sweep file's declaration is :mod:`.sweep_declaration`. This package's face joins them.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

from pydantic import ValidationError

from orchestrator.scenario import checks
from orchestrator.scenario.declaration import ScenarioFile
from orchestrator.scenario.errors import ScenarioError, first_problem, suggest
from orchestrator.scenario.merge import read_merged, set_by_path
from orchestrator.scenario.reading import read_yaml
from orchestrator.scenario.types import (
    ALGORITHMS,
    COMPONENTS,
    FIGURES,
    FMI_VERSIONS,
    INTEGRATORS,
    LIMB_FIT_INPUTS,
    PHASE_KINDS,
    RUN_AS,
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
    steps_between,
)

__all__ = [
    "load",
    "read_raw",
    "from_raw",
    "set_by_path",
    "read_yaml",
    "find_scenario",
    "shipped_scenarios",
    "DEFAULT_RESULTS",
    "ScenarioError",
    "suggest",
    "ALGORITHMS",
    "COMPONENTS",
    "FIGURES",
    "FMI_VERSIONS",
    "INTEGRATORS",
    "LIMB_FIT_INPUTS",
    "PHASE_KINDS",
    "RUN_AS",
    "Connection",
    "FitPhase",
    "FmuRef",
    "Integration",
    "MetricsSpec",
    "Phase",
    "Report",
    "Run",
    "Scenario",
    "ScenarioLimits",
    "Signal",
    "SimulatePhase",
    "steps_between",
]


#: where results go, and other scenarios' results are found, unless --results says otherwise
DEFAULT_RESULTS = Path("results")


def shipped_scenarios() -> Path:
    """The folder of the scenarios that ship with phri-cosim: package data of an installed wheel
    (``orchestrator.shipped``), or the checkout's ``scenarios/`` folder (an editable install)."""
    checkout = Path(__file__).resolve().parents[2] / "scenarios"
    if checkout.is_dir():
        return checkout
    import orchestrator.shipped as shipped  # a namespace package of data files in the wheel

    return Path(next(iter(shipped.__path__)))


def find_scenario(argument: Path) -> Path:
    """The scenario file a command names: the path itself, or, when no such file exists and the argument is a bare
    name (``case1`` or ``case1.yaml``), the shipped scenario of that name."""
    if argument.exists() or argument.parent != Path("."):
        return argument
    for candidate in (argument, argument.with_suffix(".yaml")):
        shipped = shipped_scenarios() / candidate
        if shipped.is_file():
            return shipped
    return argument


def load(path: str | Path, overrides: dict[str, Any] | None = None, results: Path = DEFAULT_RESULTS) -> Scenario:
    """Read, merge and validate a scenario; raise :class:`ScenarioError` on the first problem.

    ``overrides`` set values by dotted path in the merged file before it is validated, e.g.
    ``phases.predict.parameters.human.stiffness_scale`` or ``fmus.controller.parameters.x_0[2]`` (a phase is found
    by its name, ``[k]`` is the k-th element of a list, from 1): what a sweep varies.
    """
    path = Path(path)
    raw, sources = read_merged(path)
    return from_raw(path, raw, sources, overrides, results)


def read_raw(path: str | Path) -> tuple[dict, tuple[Path, ...]]:
    """The merged mapping of a scenario file and the files it was read from, not yet validated."""
    return read_merged(Path(path))


def from_raw(
    path: str | Path,
    raw: dict,
    sources: tuple[Path, ...],
    overrides: dict[str, Any] | None = None,
    results: Path = DEFAULT_RESULTS,
) -> Scenario:
    """Validate a merged mapping (a copy, with the overrides set) into a :class:`Scenario`."""
    import copy

    raw = copy.deepcopy(raw) if overrides else raw
    for target, value in (overrides or {}).items():
        set_by_path(raw, target, value, path)
    try:
        spec = ScenarioFile.model_validate(raw)
    except ValidationError as error:
        raise first_problem(error, raw, ScenarioFile, path) from None
    return checks.scenario(spec, checks.Where(Path(path), sources, Path(results)))
