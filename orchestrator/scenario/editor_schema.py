"""What an editor needs of the generated schemas beyond what the declaration says by itself: the loader's words
for a pattern, one title and a default on hover, the phase kinds as one choice, and each component's parameters
wherever an instance's parameters are written (``fmus.NAME.parameters``, ``phases[].parameters``,
``phases[].runs[].parameters``, a sweep's targets).

yaml-language-server (what VS Code's YAML extension runs) reads ``markdownDescription``, ``patternErrorMessage``
and ``errorMessage``; a JSON Schema validator ignores them. Its hover joins the titles of every branch of an
``anyOf`` that matches (``Parameters || Parameters``), so an optional key's ``anyOf [X, null]`` is written as the
equivalent ``oneOf``.

Which component an instance is: the file's own ``fmus: NAME: component:`` where it says (a condition at the
root, for the instance names this project's scenarios use, one per component); where the file does not say
(a file that ``extends`` another), the component of the instance's name: ``human`` is the human. An instance
of a ``path:`` FMU, or of another name, gets the generic form: a name and a value of any FMI type.
"""

from __future__ import annotations

import json
import re
from typing import Any

from orchestrator.scenario.declared_types import PATTERN_MESSAGES
from orchestrator.scenario.parameters_schema import definition_name


def for_editors(node: Any) -> Any:
    """Every schema in ``node``: pydantic's titles gone (each is the key's own name again, and the hover shows one
    per matching schema), an optional key's ``anyOf [X, null]`` or any ``anyOf`` of distinct types as ``oneOf``, a
    pattern with the loader's message, a property's hover text with its unit and default, and the words for any
    key's value said by its mapping (so that a key a component declares shows its own)."""
    if isinstance(node, list):
        return [for_editors(value) for value in node]
    if not isinstance(node, dict):
        return node
    schema: dict[str, Any] = {}
    for key, value in node.items():
        if key in NAMED:  # names → schemas: every name kept
            schema[key] = (
                {name: for_editors(inner) for name, inner in value.items()} if isinstance(value, dict) else value
            )
        elif key in ("default", "const", "enum", "examples"):
            schema[key] = value
        elif key != "title":
            schema[key] = for_editors(value)
    options = schema.get("anyOf")
    if isinstance(options, list) and (any(option == {"type": "null"} for option in options) or _exclusive(options)):
        schema["oneOf"] = schema.pop("anyOf")
    pattern = schema.get("pattern")
    if isinstance(pattern, str) and pattern in PATTERN_MESSAGES and "patternErrorMessage" not in schema:
        schema["patternErrorMessage"] = PATTERN_MESSAGES[pattern]
    values = schema.get("additionalProperties")
    if isinstance(values, dict) and "description" in values and "properties" not in schema:
        said = values.pop("description")
        schema["description"] = f"{schema['description']}: {said}" if "description" in schema else said
    properties = schema.get("properties")
    if isinstance(properties, dict):
        required = set(schema.get("required", ()))
        schema["properties"] = {key: _hover(key, prop, key in required) for key, prop in properties.items()}
    return schema


#: the words YAML 1.1 (PyYAML) reads as booleans and YAML 1.2 as text
YAML11_BOOLEANS = ("yes", "Yes", "YES", "no", "No", "NO", "on", "On", "ON", "off", "Off", "OFF")

#: the keywords whose value maps names (of properties, definitions) to schemas
NAMED = ("properties", "$defs", "patternProperties", "dependentSchemas")


def _yaml11_booleans(prop: dict[str, Any]) -> dict[str, Any]:
    """A boolean property (or an optional one) that also takes the words PyYAML, the loader's YAML 1.1, reads as
    booleans: an editor's server reads YAML 1.2, where yes, no, on and off are text."""
    words = {"enum": list(YAML11_BOOLEANS)}
    if prop.get("type") == "boolean":
        return {**{k: v for k, v in prop.items() if k != "type"}, "oneOf": [{"type": "boolean"}, words]}
    options = prop.get("oneOf")
    if isinstance(options, list) and {"type": "boolean"} in options:
        return {**prop, "oneOf": [*options, words]}
    return prop


def _exclusive(options: list[Any]) -> bool:
    """Whether no value can match two of ``options`` (each of its own JSON types; an integer is a number)."""
    seen: set[str] = set()
    for option in options:
        if not isinstance(option, dict) or "type" not in option:
            return False
        kinds = {option["type"]} if isinstance(option["type"], str) else set(option["type"])
        if kinds & {"number", "integer"}:
            kinds |= {"number", "integer"}
        if kinds & seen:
            return False
        seen |= kinds
    return True


def _hover(key: str, prop: Any, required: bool) -> Any:
    """The property's title (its key, once), description, unit and default (or that it is required), as the hover
    shows them."""
    if not isinstance(prop, dict):
        return prop
    prop = {"title": key, **_yaml11_booleans(prop)}
    if "markdownDescription" in prop or "description" not in prop:
        return prop
    text = prop["description"]
    facts = []
    if "unit" in prop and f"({prop['unit']})" not in text:
        facts.append(f"unit: {prop['unit']}")
    if required:
        facts.append("required")
    elif prop.get("default") is not None:
        facts.append(f"default: `{json.dumps(prop['default'], ensure_ascii=False)}`")
    return {**prop, "markdownDescription": text + (f"\n\n{'; '.join(facts)}" if facts else "")}


def phase_kinds(phases: dict[str, Any], kinds: dict[str, str]) -> dict[str, Any]:
    """A phase's schema chosen by its ``kind`` (``kinds``: kind → definition; the first is the default): an unknown
    kind is one message naming the kinds, not every kind's missing keys."""
    names = list(kinds)
    choices: list[dict[str, Any]] = [
        {
            "if": {"properties": {"kind": {"const": kind}}, "required": ["kind"]}
            if index
            else {"properties": {"kind": {"const": kind}}},
            "then": {"$ref": f"#/$defs/{definition}"},
        }
        for index, (kind, definition) in enumerate(kinds.items())
    ]
    return {
        "type": "object",
        "properties": {
            "kind": {
                "enum": names,
                "errorMessage": f"a phase's kind is one of {', '.join(repr(k) for k in names)}",
                "markdownDescription": f"what the phase does: {', '.join(f'`{k}`' for k in names)} "
                f"(default: `{names[0]}`)",
            }
        },
        "allOf": choices,
        **{key: phases[key] for key in ("description",) if key in phases},
    }


def instance_parameters(components: dict[str, Any]) -> list[dict[str, Any]]:
    """The root's conditions that give an instance's parameters its component's schema, in ``phases[].parameters``
    and ``phases[].runs[].parameters`` (and, in a file that ``extends``, ``fmus.NAME.parameters`` where the file
    names no component): for each instance named as a component, the component the file's ``fmus`` gives it, or
    else (the file does not say) the one of its name; a ``path:`` FMU keeps the generic form."""
    conditions = []
    for instance in components:
        for component in components:
            given = {"required": ["component"], "properties": {"component": {"const": component}}}
            conditions.append({"if": _fmus_has(instance, given), "then": _parameters_of(instance, component)})
        said = {"anyOf": [{"required": ["component"]}, {"required": ["path"]}]}
        conditions.append(
            {"if": {"not": _fmus_has(instance, said)}, "then": _parameters_of(instance, instance, fmus=True)}
        )
    return conditions


def _fmus_has(instance: str, condition: dict[str, Any]) -> dict[str, Any]:
    """The file's own ``fmus`` declares ``instance`` as ``condition`` says."""
    return {
        "required": ["fmus"],
        "properties": {"fmus": {"required": [instance], "properties": {instance: condition}}},
    }


def _parameters_of(instance: str, component: str, fmus: bool = False) -> dict[str, Any]:
    """``instance``'s parameters in the phases and their runs (and in ``fmus``) as ``component``'s."""
    # null too: an instance's mapping with every line commented out, as the loader takes it
    reference = {"oneOf": [{"$ref": f"#/$defs/{definition_name(component)}"}, {"type": "null"}]}
    parameters = {"properties": {"parameters": {"properties": {instance: reference}}}}
    phase = {"properties": {**parameters["properties"], "runs": {"items": parameters}}}
    then: dict[str, Any] = {"properties": {"phases": {"items": phase}}}
    if fmus:
        then["properties"]["fmus"] = {"properties": {instance: {"properties": {"parameters": reference}}}}
    return then


def sweep_targets(components: dict[str, Any]) -> dict[str, Any]:
    """A sweep target as a dotted path whose variable, where the instance is named as a component, is one that
    component's FMU declares (``fmus.human.parameters.stiffness_scale``,
    ``phases.predict.parameters.human.stiffness_scale``, ``phases.train.runs.a.parameters.human.M_H``); any other
    path as the loader checks it against the base scenario."""
    owners = "|".join(re.escape(name) for name in components)
    known = []
    for name, schema in components.items():
        variables = "|".join(re.escape(variable) for variable in schema.get("properties", {}))
        known.append(rf"fmus\.{re.escape(name)}\.parameters\.(?:{variables})")
        known.append(rf"phases\.[^.]+\.(?:runs\.[^.]+\.)?parameters\.{re.escape(name)}\.(?:{variables})")
    elsewhere = rf"(?!fmus\.(?:{owners})\.parameters\.|phases\.[^.]+\.(?:runs\.[^.]+\.)?parameters\.(?:{owners})\.)"
    path = {
        "type": "string",
        "minLength": 1,
        "pattern": rf"^(?:{'|'.join(known)}|{elsewhere}[A-Za-z_][^.\s]*(?:\.[^.\s]+)*)$",
        "patternErrorMessage": "must be a dotted path into the base scenario; the parameters of an instance named "
        "as one of this project's components are that component's variables (python -m fmus ports NAME)",
    }
    return {
        "oneOf": [path, {"type": "array", "items": path, "minItems": 1}],
        "description": "the dotted paths into the base scenario the value is set at (fmus.human.parameters.stiffness_scale, "
        "phases.predict.stop, fmus.controller.parameters.x_0[2])",
    }
