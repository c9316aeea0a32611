"""A sweep file read and checked into a :class:`Sweep`: its declaration (:mod:`orchestrator.sweep_schema`) checks
each field; what a field cannot say alone is checked here: exactly one of grid and random, one distribution per
random parameter and its bounds, the number of variants before any is made, and every target a path into the base
scenario."""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from pydantic import ValidationError

from . import limits
from .errors import quote
from .names import resolved
from .scenario import ScenarioError, read_yaml
from .scenario_errors import first_problem
from .sweep_schema import DISTRIBUTIONS, SweepFile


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


def variant_overrides(sweep: Sweep, values: dict[str, Any]) -> dict[str, Any]:
    """One variant's overrides of the base scenario: each parameter's value at every one of its targets."""
    return {target: values[p.name] for p in sweep.parameters for target in p.targets}


def variant_id(index: int) -> str:
    """The name of the variant at ``index`` (0-based): its folder under ``variants/`` and its row in sweep.csv."""
    return f"v{index:04d}"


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
            raise fail("grid", f"{count:.3g} combinations are more than the limit of {max_variants} variants "
                               "(limits.max_variants)")  # fmt: skip
        variants = [dict(zip(spec.grid, combination))
                    for combination in itertools.product(*(axis.values for axis in spec.grid.values()))]  # fmt: skip
    else:
        parameters, variants = _random(spec, max_variants, fail)
    _check_targets(path, base, parameters, variants[0], "grid" if spec.grid is not None else "random.parameters")
    return Sweep(path, spec.name, base, spec.metric, tuple(parameters), tuple(variants),
                 tuple(spec.phases) if spec.phases else None, Path(results))  # fmt: skip


def _random(spec: SweepFile, max_variants: int, fail) -> tuple[list[Swept], list[dict[str, Any]]]:
    """The random samples, drawn from the seed in the order the parameters are given."""
    samples = spec.random.samples
    if samples > max_variants:
        raise fail("random.samples", f"{samples:.3g} samples are more than the limit of {max_variants} variants "
                                     "(limits.max_variants)")  # fmt: skip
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
        drawn = {"uniform": lambda: rng.uniform(a, b, samples),
                 "loguniform": lambda: np.exp(rng.uniform(math.log(a), math.log(b), samples)),
                 "normal": lambda: rng.normal(a, b, samples)}[kind]()  # fmt: skip
        columns[parameter] = [float(v) for v in drawn]
    return parameters, [{key: columns[key][i] for key in columns} for i in range(samples)]


def _check_targets(path: Path, base: Path, parameters: list[Swept], values: dict[str, Any], section: str) -> None:
    """Every target must be a path into the base scenario: said here, naming the sweep file and its field."""
    import copy

    from .scenario import read_raw, set_by_path

    raw, _ = read_raw(base)
    for parameter in parameters:
        for target in parameter.targets:
            try:
                set_by_path(copy.deepcopy(raw), target, values[parameter.name], path)
            except ScenarioError as error:
                raise ScenarioError(path, f"{section}.{parameter.name}.targets", f"{quote(target)}: {error.message}"
                                    ) from None  # fmt: skip


