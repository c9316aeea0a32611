"""The JSON Schema of scenario and sweep files, written from their declarations (:mod:`orchestrator.scenario.declaration`,
:mod:`orchestrator.scenario.sweep_declaration`), and the table of keys ``scenarios/README.md`` shows, rendered from the same
descriptions.

A file that ``extends`` another may give any mapping in part (the base gives the rest), so the scenario schema
checks such a file against a twin of the declaration without its required keys; the phases, which replace an
inherited phase whole, stay complete.
"""

from __future__ import annotations

import copy
import json
from pathlib import Path
from typing import Any

from orchestrator.scenario import editor_schema
from orchestrator.scenario.declaration import MERGED, ScenarioFile
from orchestrator.scenario.parameters_schema import by_component, component_parameters, definition_name
from orchestrator.scenario.sweep_declaration import SweepFile

#: the files ``phri-cosim schema`` writes, and the scenarios folder ships
SCENARIO_SCHEMA, SWEEP_SCHEMA = "scenario.schema.json", "sweep.schema.json"
DIALECT = "https://json-schema.org/draft/2020-12/schema"
#: the first line of a scenario or sweep file that points an editor (yaml-language-server) at its schema
HINT = "# yaml-language-server: $schema="


def scenario_schema(components: dict[str, dict[str, Any]] | None = None) -> dict[str, Any]:
    """The JSON Schema of a scenario file: the declaration, or its partial twin where the file has ``extends``,
    with what an editor needs beside it (:mod:`orchestrator.scenario.editor_schema`): the component's parameters
    wherever an instance's are written, the phase kinds as one choice, the loader's messages, hover texts.
    ``components``: :func:`~orchestrator.scenario.parameters_schema.component_parameters`, read once by the caller."""
    components = component_parameters() if components is None else components
    declared = _declared_scenario_schema(components)
    definitions = declared["$defs"]
    for file in ("ScenarioFile", "ScenarioFilePart"):
        phases = next(o for o in definitions[file]["properties"]["phases"]["anyOf"] if o.get("type") == "array")
        phases["items"] = editor_schema.phase_kinds(phases["items"], {"simulate": "SimulatePhase", "fit": "FitPhase"})
    declared["allOf"] = editor_schema.instance_parameters(components)
    return {**editor_schema.for_editors(declared), "title": declared["title"]}


def _declared_scenario_schema(components: dict[str, dict[str, Any]] | None = None) -> dict[str, Any]:
    """The scenario schema as the declaration says it (what the table of keys is rendered from)."""
    generated = _keys_named(ScenarioFile.model_json_schema())
    definitions = generated.pop("$defs")
    definitions["ScenarioFile"] = generated
    partial = {}
    for model in MERGED:
        twin = copy.deepcopy(definitions[model.__name__])
        twin.pop("required", None)
        partial[f"{model.__name__}Part"] = _retarget(twin, {m.__name__ for m in MERGED})
    definitions.update(partial)
    # what only a whole file can say: an FMU is one of this project's components or a file, not both, not neither
    definitions["Fmu"]["oneOf"] = [{"required": ["component"]}, {"required": ["path"]}]
    # and a component's parameters are the ones its FMU declares (read from the FMUs, not written twice)
    components = component_parameters() if components is None else components
    for name, parameters in components.items():
        definitions[definition_name(name)] = parameters
    for fmu in ("Fmu", "FmuPart"):
        definitions[fmu]["allOf"] = by_component(components)
    return {
        "$schema": DIALECT,
        "$id": SCENARIO_SCHEMA,
        "title": "phri-cosim scenario",
        "description": generated.get("description", ""),
        "type": "object",
        "if": {"required": ["extends"]},
        "then": {"$ref": "#/$defs/ScenarioFilePart"},
        "else": {"$ref": "#/$defs/ScenarioFile"},
        "$defs": dict(sorted(definitions.items())),
    }


def _retarget(node: Any, merged: set[str]) -> Any:
    """References to a merged mapping's declaration point at its partial twin."""
    if isinstance(node, dict):
        reference = node.get("$ref", "")
        if reference.startswith("#/$defs/") and reference.removeprefix("#/$defs/") in merged:
            node = {**node, "$ref": reference + "Part"}
        return {key: _retarget(value, merged) for key, value in node.items()}
    if isinstance(node, list):
        return [_retarget(value, merged) for value in node]
    return node


def _keys_named(node: Any) -> Any:
    """A mapping whose keys follow a pattern (pydantic's ``patternProperties``, which lets any other key through)
    as the loader takes it: every key must match (``propertyNames``), every value the declared schema."""
    if isinstance(node, dict):
        node = {key: _keys_named(value) for key, value in node.items()}
        patterns = node.get("patternProperties")
        if isinstance(patterns, dict) and len(patterns) == 1 and "additionalProperties" not in node:
            pattern, values = next(iter(patterns.items()))
            node = {key: value for key, value in node.items() if key != "patternProperties"}
            node.update(propertyNames={"pattern": pattern}, additionalProperties=values)
        return node
    if isinstance(node, list):
        return [_keys_named(value) for value in node]
    return node


def sweep_schema(components: dict[str, dict[str, Any]] | None = None) -> dict[str, Any]:
    """The JSON Schema of a sweep file: the declaration, exactly one of ``grid`` and ``random``, and each target a
    dotted path whose variable, for an instance named as a component, is that component's."""
    declared = _declared_sweep_schema()
    definitions = declared["$defs"]
    exactly_one = "give exactly one of 'grid' and 'random'"
    given = {key: {"required": [key], "properties": {key: {"type": "object"}}} for key in ("grid", "random")}
    declared["anyOf"] = [{**given[key], "errorMessage": exactly_one} for key in ("grid", "random")]
    declared["if"] = given["grid"]  # then random is absent or null, as the loader takes it
    declared["then"] = {"properties": {"random": {"type": "null", "errorMessage": exactly_one}}}
    targets = editor_schema.sweep_targets(component_parameters() if components is None else components)
    for holder in ("GridAxis", "Distribution"):
        definitions[holder]["properties"]["targets"] = targets
    return {**editor_schema.for_editors(declared), "title": declared["title"]}


def _declared_sweep_schema() -> dict[str, Any]:
    """The sweep schema as the declaration says it."""
    generated = _keys_named(SweepFile.model_json_schema())
    return {"$schema": DIALECT, "$id": SWEEP_SCHEMA, "title": "phri-cosim sweep", **generated}


def schemas() -> dict[str, dict[str, Any]]:
    """File name → schema, for every file ``phri-cosim schema`` writes."""
    components = component_parameters()  # the FMUs' model descriptions, read once for both
    return {SCENARIO_SCHEMA: scenario_schema(components), SWEEP_SCHEMA: sweep_schema(components)}


def text(schema: dict[str, Any]) -> str:
    """A schema as the file holds it (stable: keys in the declaration's order, two-space indent)."""
    return json.dumps(schema, indent=2, ensure_ascii=False) + "\n"


def write(folder: Path) -> list[Path]:
    """Write every schema into ``folder``; the files written."""
    from orchestrator.storage.results import atomic_write

    folder.mkdir(parents=True, exist_ok=True)
    return [atomic_write(folder / name, text(schema)) for name, schema in schemas().items()]


# -- the table of keys -----------------------------------------------------------------------------------------


def keys_table(schema: dict[str, Any], definition: str) -> list[str]:
    """Markdown rows, one per key of ``definition`` and of the mappings it holds (``fmus.NAME.solver.method``),
    each with its type, default and description: what ``scenarios/README.md`` shows between its markers."""
    definitions = schema["$defs"]
    rows = ["| key | type | default | meaning |", "|---|---|---|---|"]

    def walk(name: str, prefix: str, seen: tuple[str, ...]) -> None:
        declared = definitions[name]
        required = set(declared.get("required", ()))
        for key, prop in declared.get("properties", {}).items():
            path = f"{prefix}{key}"
            kind, inner = _kind(prop)
            if "unit" in prop and f"({prop['unit']})" not in kind:
                kind += f" ({prop['unit']})"
            default = "required" if key in required else _default(prop)
            meaning = prop.get("description", "").removesuffix(f" ({prop.get('unit')})")
            if not meaning and len(inner) == 1:  # a mapping of its own: what its declaration says it is
                meaning = definitions[inner[0][0]].get("description", "")
            rows.append(f"| `{path}` | {kind} | {default} | {_cell(meaning)} |")
            for target, suffix in inner:
                if target in seen:
                    continue
                step = suffix
                if len(inner) > 1:  # one of several kinds of mapping (the phases, the events): each with its heading
                    kind_of = definitions[target]["properties"].get("kind")
                    if kind_of is not None:
                        label = f"a {kind_of.get('const') or (kind_of.get('enum') or [target])[0]} phase"
                    else:  # an event: by the key that says what it does, its last property
                        key = list(definitions[target]["properties"])[-1]
                        label = f"{'an' if key[0] in 'aeiou' else 'a'} {key} event"
                    rows.append(
                        f"| `{path}{suffix}` | {label} | | {_cell(definitions[target].get('description', ''))} |"
                    )
                walk(target, f"{path}{step}.", seen + (target,))

    walk(definition, "", (definition,))
    return rows


def _kind(prop: dict[str, Any]) -> tuple[str, list[tuple[str, str]]]:
    """A property's type in words, and the declarations it holds with the path step to them."""
    options = [p for p in prop.get("anyOf", [prop]) if p.get("type") != "null"]
    words, inner = [], []
    for option in options:
        if "$ref" in option:
            name = option["$ref"].rsplit("/", 1)[-1]
            words.append("mapping")
            inner.append((name, ""))
        elif "enum" in option:
            words.append(" \\| ".join(f"`{v}`" for v in option["enum"]))
        elif "const" in option:
            words.append(f"`{option['const']}`")
        elif option.get("type") == "array":
            items = option.get("items", {})
            refs = [i["$ref"] for i in items.get("oneOf", [items]) if "$ref" in i]
            words.append("list of mappings" if refs else f"list of {_plain(items)}")
            inner += [(r.rsplit("/", 1)[-1], "[]") for r in refs]
        elif option.get("type") == "object":
            values = option.get("additionalProperties", {})
            if isinstance(values, dict) and "$ref" in values:
                inner.append((values["$ref"].rsplit("/", 1)[-1], ".NAME"))
                words.append("NAME → mapping")
            else:
                words.append(f"NAME → {_plain(values) if isinstance(values, dict) else 'value'}")
        else:
            words.append(_plain(option))
    return " or ".join(dict.fromkeys(words)) or "value", inner


def _plain(option: dict[str, Any]) -> str:
    kind = option.get("type")
    if "anyOf" in option:
        return " or ".join(dict.fromkeys(_plain(o) for o in option["anyOf"] if o.get("type") != "null"))
    if "enum" in option:
        return " \\| ".join(f"`{v}`" for v in option["enum"])
    bounds = [
        f"{symbol} {_number(option[key])}"
        for key, symbol in (("exclusiveMinimum", ">"), ("minimum", "≥"), ("exclusiveMaximum", "<"), ("maximum", "≤"))
        if key in option and isinstance(option[key], (int, float)) and abs(option[key]) < 1e16
    ]
    word = (
        {
            "number": "number",
            "integer": "whole number",
            "string": "text",
            "boolean": "boolean",
            "array": "list",
            "object": "mapping",
        }.get(kind, "value")
        if isinstance(kind, str)
        else " or ".join(kind)
        if isinstance(kind, list)
        else "value"
    )
    unit = f" ({option['unit']})" if "unit" in option else ""
    return word + (f" {', '.join(bounds)}" if bounds else "") + unit


def _number(value: float) -> str:
    return f"{value:,}" if isinstance(value, int) or float(value).is_integer() and abs(value) >= 1e4 else f"{value:g}"


def _default(prop: dict[str, Any]) -> str:
    if "default" not in prop or prop["default"] is None:
        return ""
    value = prop["default"]
    return f"`{json.dumps(value) if not isinstance(value, str) else value}`" if value != "" else '`""`'


def _cell(text: str) -> str:
    return text.replace("|", "\\|").replace("\n", " ")


#: the markers of ``scenarios/README.md`` between which the tables of keys go
MARKERS = {"scenario": ("<!-- keys: scenario -->", "ScenarioFile"), "sweep": ("<!-- keys: sweep -->", "SweepFile")}
END = "<!-- end -->"


def rendered_readme(text_now: str) -> str:
    """``text_now`` with the tables of keys between its markers rendered from the schemas' descriptions."""
    from orchestrator.errors import InputError

    tables = {
        "scenario": keys_table(_declared_scenario_schema(), "ScenarioFile"),
        "sweep": keys_table(_with_defs(_declared_sweep_schema(), "SweepFile"), "SweepFile"),
    }
    for kind, (marker, _) in MARKERS.items():
        start = text_now.find(marker)
        end = text_now.find(END, start)
        if start < 0 or end < 0:
            raise InputError(f"the Markdown file has no '{marker}' ... '{END}' section for the {kind} keys")
        text_now = text_now[: start + len(marker)] + "\n" + "\n".join(tables[kind]) + "\n" + text_now[end:]
    return text_now


def render_readme(path: Path) -> Path:
    """Render the tables of keys into the Markdown file ``path`` (see :func:`rendered_readme`)."""
    from orchestrator.errors import InputError
    from orchestrator.storage.results import atomic_write

    try:
        current = path.read_text()
    except OSError as error:
        raise InputError(f"{path}: cannot read it ({error.strerror or error})") from None
    try:
        return atomic_write(path, rendered_readme(current))
    except InputError as error:
        raise InputError(f"{path}: {error}") from None


def _with_defs(schema: dict[str, Any], name: str) -> dict[str, Any]:
    """A schema whose root is also ``$defs[name]`` (the sweep's root is its declaration itself)."""
    root = {key: value for key, value in schema.items() if key != "$defs"}
    return {**schema, "$defs": {**schema.get("$defs", {}), name: root}}
