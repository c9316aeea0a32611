"""The declaration of a sweep file: a base scenario, the parameters to vary (a grid, or random samples from stated
distributions with a seed), the metric to plot, the phases to run. :func:`orchestrator.sweep.study.load_sweep` validates
with it and checks what a field cannot say alone (exactly one of grid and random, one distribution per parameter,
the number of variants, every target a path into the base scenario); :mod:`orchestrator.scenario.json_schema` writes it as JSON
Schema."""

from __future__ import annotations

from typing import Annotated, Any

from pydantic import BeforeValidator, Field, PlainValidator, WithJsonSchema
from pydantic_core import PydanticCustomError

from orchestrator.errors import quote
from orchestrator.scenario.declared_types import WHOLE, Declared, Name, Number, Text, number_problem

#: the distributions a random parameter is drawn from
DISTRIBUTIONS = ("uniform", "loguniform", "normal", "choice")


def _one_or_more(value: Any) -> Any:
    return [value] if isinstance(value, str) else value


Targets = Annotated[
    list[Text],
    BeforeValidator(_one_or_more),
    Field(min_length=1),
    WithJsonSchema(
        {
            "anyOf": [
                {"type": "string", "minLength": 1},
                {"type": "array", "items": {"type": "string", "minLength": 1}, "minItems": 1},
            ],
            "description": "the dotted paths into the base scenario the value is set at (fmus.human.parameters.stiffness_scale, "
            "phases.predict.stop, fmus.controller.parameters.x_0[2])",
        }
    ),
]


def _value(value: Any) -> Any:
    """A grid's value: a finite number, a boolean or a text."""
    if isinstance(value, (bool, str)):
        return value
    problem = number_problem(value) if isinstance(value, (int, float)) else None
    if problem or not isinstance(value, (int, float)):
        raise PydanticCustomError(
            "value", problem or "must be a number, a boolean or a string, not {value}", {"value": quote(value)}
        )
    return value


Value = Annotated[Any, PlainValidator(_value), WithJsonSchema({"type": ["number", "boolean", "string"]})]
Bounds = Annotated[list[Number], Field(min_length=2, max_length=2)]


class GridAxis(Declared):
    """One parameter of a grid: every combination of the grid's values is a variant."""

    targets: Targets
    values: Annotated[list[Value], Field(min_length=1)] = Field(description="the values, in order")


class Distribution(Declared):
    """Targets and exactly one distribution (uniform, loguniform, normal or choice): one random parameter."""

    targets: Targets
    uniform: Bounds | None = Field(None, description="[low, high]")
    loguniform: Bounds | None = Field(None, description="[low, high], both positive: uniform in the logarithm")
    normal: Bounds | None = Field(None, description="[mean, standard deviation]")
    choice: Annotated[list[Value], Field(min_length=1)] | None = Field(
        None, description="the values to choose from, with equal chances"
    )


class Random(Declared):
    """Random samples, reproducible from the seed."""

    samples: Annotated[int, Field(ge=1, le=10**15), WHOLE] = Field(description="the number of variants")
    seed: Annotated[int, Field(ge=0, lt=2**63), WHOLE] = Field(description="the seed of numpy's default generator")
    parameters: Annotated[dict[Name, Distribution], Field(min_length=1)] = Field(
        description="parameter name (a column of sweep.csv) → its targets and distribution"
    )


class SweepLimits(Declared):
    max_variants: Annotated[int, Field(ge=1, le=10**9), WHOLE] = Field(
        100_000, description="the variants one sweep may run"
    )


class SweepFile(Declared):
    """A study over a base scenario, each variant run as a task on dask.distributed."""

    name: Name = Field(description="names the sweep's plots")
    base: Text = Field(description="the base scenario file, relative to the sweep file")
    description: str = Field("", description="what the study is for")
    metric: Text = Field(
        description="the metric plotted against each parameter (a column of sweep.csv: "
        "force_reduction, proposed.rms_force, cases.NAME.force_reduction)"
    )
    grid: Annotated[dict[Name, GridAxis], Field(min_length=1)] | None = Field(
        None, description="parameter name → its targets and values (exactly one of grid and random)"
    )
    random: Random | None = None
    phases: Annotated[list[Text], Field(min_length=1)] | None = Field(
        None, description="the base scenario's phases a variant runs, with the phases they read (default: all)"
    )
    limits: SweepLimits | None = None
