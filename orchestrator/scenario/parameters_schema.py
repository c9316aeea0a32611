"""The parameters and start values of each of this project's components, as JSON Schema, read from the FMUs' own
declarations (their ``modelDescription.xml``, which the FMUs' classes write): what an editor completes, explains and
checks inside ``fmus: NAME: parameters:`` when ``component`` names one of them.

What a scenario may set is what the master sets (:func:`orchestrator.core.structure._check_parameters`): a parameter or an
input that is not a constant, by its name, or a vector of the FMI 2.0 elements ``x[1]`` … ``x[n]`` by its base name
as a list, or one element by its own name.
"""

from __future__ import annotations

import re
from typing import Any

#: FMI 2.0 types and the JSON Schema types of their values
JSON_TYPES = {
    "Real": "number",
    "Integer": "integer",
    "Enumeration": "integer",
    "Boolean": "boolean",
    "String": "string",
}
_ELEMENT = re.compile(r"^(?P<base>.+)\[(?P<index>\d+)\]$")


def _settable(variable: Any) -> bool:
    return variable.causality in ("parameter", "input") and variable.variability != "constant"


def _value(variable: Any) -> Any:
    """The variable's start value as the scenario would write it."""
    start = variable.start
    if start is None:
        return None
    if variable.type == "Real":
        return float(start)
    if variable.type in ("Integer", "Enumeration"):
        return int(start)
    if variable.type == "Boolean":
        return start if isinstance(start, bool) else str(start).lower() == "true"
    return str(start)


def _words(variable: Any, default: Any) -> str:
    """The hover text: what it is, its unit, its range and its default."""
    facts = [
        f"unit {variable.unit}" if variable.unit else None,
        f"from {variable.min}" if variable.min is not None else None,
        f"to {variable.max}" if variable.max is not None else None,
        f"default {default!r}" if default is not None else None,
    ]
    said = ", ".join(fact for fact in facts if fact)
    return f"{variable.description or variable.name} ({variable.causality}{'; ' + said if said else ''})"


def _scalar(variable: Any) -> dict[str, Any]:
    schema: dict[str, Any] = {"type": JSON_TYPES[variable.type]}
    if variable.type == "Real":
        schema["type"] = ["number", "integer"]  # YAML's 2 for 2.0
    for key, bound in (("minimum", variable.min), ("maximum", variable.max)):
        if bound is not None and variable.type in ("Real", "Integer"):
            schema[key] = float(bound) if variable.type == "Real" else int(bound)
    return schema


def parameters_schema(model_variables: list[Any]) -> dict[str, Any]:
    """One FMU's settable variables (fmpy's ``ModelDescription.modelVariables``) as the schema of its
    ``parameters:`` mapping: every name described, with its type, range and default; no other name."""
    properties: dict[str, Any] = {}
    vectors: dict[str, list[Any]] = {}
    for variable in model_variables:
        if not _settable(variable) or variable.type not in JSON_TYPES:
            continue
        default = _value(variable)
        words = _words(variable, default)
        properties[variable.name] = {
            **_scalar(variable),
            "description": words,
            "markdownDescription": words,
            **({"default": default} if default is not None else {}),
        }
        element = _ELEMENT.match(variable.name)
        if element:
            vectors.setdefault(element["base"], []).append(variable)
    for base, elements in vectors.items():
        if base in properties:
            continue
        first, size = elements[0], len(elements)
        defaults = [_value(v) for v in elements]
        what = re.sub(r"\s*\((component|element) \d+\)$", "", first.description or base)
        words = (
            f"{what} ({first.causality}; a list of {size}"
            + (f", unit {first.unit}" if first.unit else "")
            + (f", default {defaults!r}" if all(d is not None for d in defaults) else "")
            + ")"
        )
        properties[base] = {
            "type": "array",
            "items": _scalar(first),
            "minItems": size,
            "maxItems": size,
            "description": words,
            "markdownDescription": words,
            **({"default": defaults} if all(d is not None for d in defaults) else {}),
        }
    return {"type": "object", "properties": dict(sorted(properties.items())), "additionalProperties": False}


def component_parameters() -> dict[str, dict[str, Any]]:
    """Component → the schema of its ``parameters:``, from its FMI 2.0 FMU (built when missing or stale)."""
    from fmpy import read_model_description

    from fmus import build

    paths = build.ensure_built(None)
    return {name: parameters_schema(read_model_description(str(path)).modelVariables) for name, path in paths.items()}


def definition_name(component: str) -> str:
    """The ``$defs`` entry of a component's parameters."""
    return "Parameters_" + "".join(part.capitalize() for part in component.split("_"))


def by_component(components: dict[str, dict[str, Any]]) -> list[dict[str, Any]]:
    """The ``allOf`` of an FMU's schema: where ``component`` names one, ``parameters`` is that one's."""
    return [
        {
            "if": {"properties": {"component": {"const": name}}, "required": ["component"]},
            "then": {"properties": {"parameters": {"$ref": f"#/$defs/{definition_name(name)}"}}},
        }
        for name in components
    ]
