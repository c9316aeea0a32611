"""A sweep file read and checked into a :class:`Sweep`: its declaration (:mod:`orchestrator.scenario.sweep_declaration`) checks
each field; what a field cannot say alone is checked here: exactly one of grid and random, one distribution per
random parameter and its bounds, the number of variants before any is made, and every target a path into the base
scenario."""

from __future__ import annotations

import itertools
import math
import re
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from pydantic import ValidationError

from orchestrator.core import limits
from orchestrator.errors import InputError, quote
from orchestrator.scenario import read_yaml
from orchestrator.scenario.errors import first_problem
from orchestrator.scenario.sweep_declaration import DISTRIBUTIONS, SweepFile
from orchestrator.scenario.where import ScenarioError
from orchestrator.storage.names import resolved


@dataclass(frozen=True)
class Swept:
    name: str
    targets: tuple[str, ...]


@dataclass(frozen=True)
class Sweep:
    path: Path
    name: str
    base: Path
    metric: str
    parameters: tuple[Swept, ...]
    variants: tuple[dict[str, Any], ...]  # parameter name → value
    phases: tuple[str, ...] | None
    results: Path = Path("results")  # the results root the base scenario's SCENARIO/FIT networks come from
    section: str = "grid"  # where the parameters are declared: 'grid' or 'random.parameters'


#: the columns of sweep.csv beside the parameters', and the first part of its metric columns' names (proposed.lag_deg,
#: cases.case2.force_reduction, safety.peak_force; force_reduction itself): no parameter may take such a name
FIXED_COLUMNS = ("variant", "status", "error")
CONTROLLERS = ("impedance", "proposed", "proposed_adaptive")
METRIC_SECTIONS = (*CONTROLLERS, "cases", "safety")


def column_problem(name: str) -> str | None:
    """Why a parameter cannot be named ``name`` (its column in sweep.csv would clash with another), or None."""
    if name in FIXED_COLUMNS or name.startswith("_"):
        return (
            f"is a column of sweep.csv itself ({', '.join(FIXED_COLUMNS)}; a name starting with '_' is never written)"
        )
    if name.split(".")[0] in METRIC_SECTIONS and "." in name or name.startswith("force_reduction"):
        return "is the name of a metric's column in sweep.csv"
    return None


def variant_overrides(sweep: Sweep, values: dict[str, Any]) -> dict[str, Any]:
    """One variant's overrides of the base scenario: each parameter's value at every one of its targets."""
    return {target: values[p.name] for p in sweep.parameters for target in p.targets}


def variant_id(index: int) -> str:
    """The name of the variant at ``index`` (0-based): its folder under ``variants/`` and its row in sweep.csv."""
    return f"v{index:04d}"


def select_phases(scenario: Any, names: tuple[str, ...] | None, sweep_file: Path | str = "") -> Any:
    """The base scenario with only the phases ``names`` (None: all of them), which must include the phases they read:
    a simulate phase's fit (network_from), a fit's recorded phases (data). Problems name ``sweep_file``'s phases."""
    from dataclasses import replace

    from orchestrator.scenario import suggest
    from orchestrator.scenario.types import FitPhase, SimulatePhase

    if names is None:
        return scenario
    known = [p.name for p in scenario.phases]
    for name in names:
        if name not in known:
            raise ScenarioError(
                sweep_file,
                "phases",
                f"the base scenario {scenario.path.name} has no phase {quote(name)}{suggest(name, known)}",
            )
    for phase in scenario.phases:
        needs = (
            [phase.network_from]
            if isinstance(phase, SimulatePhase) and phase.network_from
            else list(phase.data)
            if isinstance(phase, FitPhase)
            else []
        )
        missing = [need for need in needs if need not in names]
        if phase.name in names and missing:
            raise ScenarioError(
                sweep_file,
                "phases",
                f"phase {quote(phase.name)} reads phase {quote(missing[0])} of {scenario.path.name}: name it too",
            )
    return replace(scenario, phases=tuple(p for p in scenario.phases if p.name in names))


def blamed(sweep: Sweep, values: dict[str, Any], error: InputError) -> InputError:
    """A problem a variant's values make in a valid base, said of the sweep file's parameter that set it."""
    field = getattr(error, "field", "") or ""

    def within(inner: str, outer: str) -> bool:  # whole path segments: 'sto' is not within 'stop'
        return inner == outer or inner.startswith((f"{outer}.", f"{outer}["))

    culprit = next(
        (
            p
            for p in sweep.parameters
            for target in p.targets
            if field and (within(field, target) or within(target, field))
        ),
        None,
    )
    if culprit is None and not field:  # a check of the FMUs' (no field): its "parameters of 'FMU': NAME" says whose
        culprit = next(
            (p for p in sweep.parameters for target in p.targets if _parameter_said(target, str(error))), None
        )
    where = f"{sweep.section}.{culprit.name}" if culprit else sweep.section
    said = f"{field}: {getattr(error, 'message', error)}" if field else str(getattr(error, "message", error))
    shown = ", ".join(f"{name}={quote(value)}" for name, value in values.items())
    return ScenarioError(sweep.path, where, f"with {shown} the base {sweep.base.name} is refused: {said}")


def _parameter_said(target: str, text: str) -> bool:
    """Whether ``text`` (a master's check) names the FMU parameter that ``target`` sets:
    ``fmus.FMU.parameters.NAME`` or ``....parameters.FMU.NAME`` (a phase's, a run's), an element's index dropped."""
    parts = re.sub(r"\[\d+\]", "", target).split(".")
    if len(parts) < 3:
        return False
    fmu, name = (parts[-3], parts[-1]) if parts[-2] == "parameters" else (parts[-2], parts[-1])
    return f"parameters of '{fmu}': {name}" in text


def load_sweep(path: str | Path, results: Path = Path("results")) -> Sweep:
    """Read and validate a sweep file; :class:`ScenarioError` names the field of a problem."""
    path = Path(path)
    raw = read_yaml(path)
    try:
        spec = SweepFile.model_validate(raw)
    except ValidationError as error:
        raise first_problem(error, raw, SweepFile, path) from None

    def fail(field: str, message: str) -> ScenarioError:
        return ScenarioError(path, field, message)

    max_variants = spec.limits.max_variants if spec.limits is not None else limits.MAX_VARIANTS
    try:
        base = resolved(path.parent / spec.base)
        if base.is_dir():
            raise fail("base", f"{base}: is a folder, not a scenario file")
        if not base.is_file():
            raise fail("base", f"{base}: scenario file not found")
    except OSError as error:  # a name too long for the file system
        raise fail("base", f"{quote(spec.base)}: cannot be read ({error.strerror or error})") from None
    if (spec.grid is None) == (spec.random is None):
        raise fail("grid", "give exactly one of 'grid' (every combination) or 'random' (samples)")
    if spec.grid is not None:
        parameters = [Swept(name, tuple(axis.targets)) for name, axis in spec.grid.items()]
        count = math.prod(len(axis.values) for axis in spec.grid.values())  # before any combination is made
        if count > max_variants:
            raise fail(
                "grid",
                f"{count:.3g} combinations are more than the limit of {max_variants} variants (limits.max_variants)",
            )
        variants = [
            dict(zip(spec.grid, combination))
            for combination in itertools.product(*(axis.values for axis in spec.grid.values()))
        ]
    else:
        parameters, variants = _random(spec, max_variants, fail)
    section = "grid" if spec.grid is not None else "random.parameters"
    _check_columns_and_targets(parameters, lambda name, what: fail(f"{section}.{name}", what))
    _check_targets(path, base, parameters, variants[0], section)
    return Sweep(
        path,
        spec.name,
        base,
        spec.metric,
        tuple(parameters),
        tuple(variants),
        tuple(spec.phases) if spec.phases else None,
        Path(results),
        section,
    )


def _random(spec: SweepFile, max_variants: int, fail) -> tuple[list[Swept], list[dict[str, Any]]]:
    """The random samples, drawn from the seed in the order the parameters are given."""
    samples = spec.random.samples
    if samples > max_variants:
        raise fail(
            "random.samples",
            f"{samples:.3g} samples are more than the limit of {max_variants} variants (limits.max_variants)",
        )
    rng = np.random.default_rng(spec.random.seed)
    parameters, columns = [], {}
    for parameter, distribution in spec.random.parameters.items():
        where = f"random.parameters.{parameter}"
        kinds = [kind for kind in DISTRIBUTIONS if getattr(distribution, kind) is not None]
        if len(kinds) != 1:
            raise fail(where, f"must give targets and one distribution of {', '.join(DISTRIBUTIONS)}")
        kind, arguments = kinds[0], getattr(distribution, kinds[0])
        parameters.append(Swept(parameter, tuple(distribution.targets)))
        if kind == "choice":
            columns[parameter] = [arguments[int(i)] for i in rng.integers(0, len(arguments), samples)]
            continue
        a, b = (0.0 if v == 0 else v for v in arguments)  # -0.0 is 0 (numpy refuses a negative zero's scale)
        if kind in ("uniform", "loguniform") and not a <= b:
            raise fail(f"{where}.{kind}", f"the lower bound {a:g} must not exceed the upper {b:g}")
        if kind == "loguniform" and not a > 0:
            raise fail(f"{where}.loguniform", f"the bounds must be positive, not [{a:g}, {b:g}]")
        if kind == "normal" and not b >= 0:
            raise fail(f"{where}.normal", f"the standard deviation must not be negative, not {b:g}")
        try:
            with np.errstate(over="ignore"):
                drawn = {
                    "uniform": lambda: rng.uniform(a, b, samples),
                    "loguniform": lambda: np.exp(rng.uniform(math.log(a), math.log(b), samples)),
                    "normal": lambda: rng.normal(a, b, samples),
                }[kind]()
        except (OverflowError, ValueError) as error:  # numpy's uniform refuses a range past the largest float
            raise fail(f"{where}.{kind}", f"cannot draw from [{a:g}, {b:g}] ({error})") from None
        if not np.all(np.isfinite(drawn)):
            raise fail(f"{where}.{kind}", f"[{a:g}, {b:g}] draws values beyond the largest float; narrow it")
        columns[parameter] = [float(v) for v in drawn]
    return parameters, [{key: columns[key][i] for key in columns} for i in range(samples)]


def _check_columns_and_targets(parameters: list[Swept], fail) -> None:
    """Each parameter its own column and its own targets: a target set by two parameters holds only the last one's
    value, and the table would say otherwise."""
    owner: dict[str, str] = {}
    for parameter in parameters:
        problem = column_problem(parameter.name)
        if problem:
            raise fail(parameter.name, f"{quote(parameter.name)} {problem}: choose another name")
        for target in parameter.targets:
            element = re.sub(r"\[(\d+)\]", lambda m: f"[{int(m.group(1))}]", target)  # [01] is [1]
            if element in owner:
                raise fail(
                    f"{parameter.name}.targets",
                    f"{quote(target)} is also a target of {quote(owner[element])}: "
                    "a target takes one parameter's value",
                )
            owner[element] = parameter.name


def _check_targets(path: Path, base: Path, parameters: list[Swept], values: dict[str, Any], section: str) -> None:
    """Every target must be a path into the base scenario: said here, naming the sweep file and its field."""
    import copy

    from orchestrator.scenario import read_raw, set_by_path

    raw, _ = read_raw(base)
    for parameter in parameters:
        for target in parameter.targets:
            try:
                set_by_path(copy.deepcopy(raw), target, values[parameter.name], path)
            except ScenarioError as error:
                raise ScenarioError(
                    path, f"{section}.{parameter.name}.targets", f"{quote(target)}: {error.message}"
                ) from None
