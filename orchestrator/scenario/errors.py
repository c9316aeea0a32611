"""A scenario's problems as one line each: :class:`ScenarioError`, and the declaration's validation errors
(pydantic's) said as the loader says them: the file, the field as written (``phases.fit.skip``, ``record[2]``), what
is wrong, and a close match for a misspelt key or choice."""

from __future__ import annotations

from pathlib import Path
from typing import Any

from orchestrator.errors import InputError, suggest  # noqa: F401 - the scenario layer's name too
from orchestrator.scenario.where import ScenarioError  # noqa: F401 - the scenario layer's error, named here too


def first_problem(error: Any, raw: dict, root: type, path: Path | str) -> ScenarioError:
    """The first of a declaration's validation errors as a :class:`ScenarioError`: an unknown key before anything
    else (as a reader sees a misspelt key first), then in the order of the declaration."""
    errors = error.errors(include_url=False)
    chosen = min(errors, key=lambda e: e["type"] != "extra_forbidden")
    where = field_name(chosen["loc"], raw, chosen["type"]) + suffix(chosen)
    if chosen["type"] == "union_tag_invalid":  # a phase's kind that is none of the kinds
        where += ".kind"
    return ScenarioError(path, where, message(chosen, root))


def field_name(loc: tuple, raw: object, kind: str = "") -> str:
    """A validation error's location as the loader writes a field: keys joined by '.', list items ``[k]`` from 1,
    a phase by its name (``phases.fit.skip``) unless its name is what is wrong; the phases' kinds left out."""
    from orchestrator.scenario.declaration import PHASE_MODELS
    from orchestrator.storage.names import NAME

    parts: list[str] = []
    node: object = raw
    steps = list(loc[:-1] if loc[-1:] == ("[key]",) else loc)
    if loc[-1:] == ("[key]",) and kind != "literal_error":
        steps = steps[:-1]  # a key that is not a name: the mapping it is in (the message quotes the key)
    i = 0
    while i < len(steps):
        step = steps[i]
        if type(step) is int and not isinstance(node, dict):  # a list's item (a mapping's key 5 is a key, below)
            item = node[step] if isinstance(node, list) and step < len(node) else None
            named = item.get("name") if isinstance(item, dict) else None
            if parts == ["phases"] and i + 1 < len(steps) and steps[i + 1] in PHASE_MODELS:
                i += 1  # the tag pydantic puts after a phase
            if (
                parts == ["phases"]
                and isinstance(named, str)
                and NAME.fullmatch(named)
                and steps[i + 1 : i + 2] != ["name"]
            ):
                parts.append(named)
            else:
                parts[-1:] = [f"{parts[-1] if parts else ''}[{step + 1}]"]
            node = item
        else:
            parts.append(str(step))
            node = node.get(step, node.get(str(step))) if isinstance(node, dict) else None
        i += 1
    return ".".join(parts) or "(top level)"


def message(error: dict, root: type) -> str:
    """What a validation error says is wrong, in the loader's words."""
    from orchestrator.errors import quote
    from orchestrator.scenario.declared_types import PATTERN_MESSAGES, TEXT_PATTERN

    kind, value, context = error["type"], error.get("input"), error.get("ctx") or {}

    def number(v: Any) -> str:  # a 5,000-digit integer is quoted short
        return quote(v) if isinstance(v, int) else f"{v:g}"

    if kind == "missing":
        return "missing (required)"
    if kind == "extra_forbidden":
        allowed = declared_keys(root, error["loc"][:-1])
        return f"unknown key{suggest(str(error['loc'][-1])[:100], allowed)}"
    if kind == "float_type":
        large = isinstance(value, int) and not isinstance(value, bool)
        return f"is too large ({quote(value)})" if large else f"must be a number, not {quote(value)}"
    if kind == "int_type":
        return f"must be a whole number, not {quote(value)}"
    if kind == "finite_number":
        return f"must be finite, not {value}"
    if kind == "greater_than":
        return (
            f"must be positive, not {number(value)}"
            if context["gt"] == 0
            else f"must be more than {number(context['gt'])}, not {number(value)}"
        )
    if kind == "greater_than_equal":
        return f"must be at least {number(context['ge'])}, not {number(value)}"
    if kind == "less_than_equal":
        return f"must be at most {number(context['le'])}, not {number(value)}"
    if kind == "less_than":
        return f"must be below {number(context['lt'])}, not {number(value)}"
    if kind in ("literal_error", "union_tag_invalid"):
        import re

        expected = context.get("expected") or context.get("expected_tags", "")
        choices = re.findall(r"'([^']*)'", expected) or [c.strip() for c in expected.split(",")]
        given = value if kind == "literal_error" else value.get("kind")
        if error["loc"][-1:] == ("[key]",):
            return f"unknown key{suggest(str(given)[:100], choices)}"
        return f"must be one of {', '.join(choices)}, not {quote(given)}{suggest(str(given), choices)}"
    if kind == "union_tag_not_found":
        return f"must be a mapping, not {type(value).__name__}"
    if kind == "string_type" and error["loc"][-1:] == ("[key]",):
        return f"a key must be text, not {quote(value)}"
    if kind in ("string_type", "string_too_short"):
        pattern, least = _string_rule(declared_at(root, error["loc"]))
        if kind == "string_type" and pattern in PATTERN_MESSAGES and pattern != TEXT_PATTERN:
            return f"{PATTERN_MESSAGES[pattern]}, not {quote(value)}"  # what the text must say, not only that it is one
        return f"must be a {'non-empty ' if least else ''}string, not {quote(value)}"
    if kind == "string_too_long":
        return f"must be at most {context['max_length']} characters, not {quote(value)}"
    if kind == "string_pattern_mismatch":
        return f"{PATTERN_MESSAGES.get(context['pattern'], 'is not of the form ' + context['pattern'])}, not {quote(value)}"
    if kind in ("model_type", "dict_type", "model_attributes_type", "list_type"):
        what = "a list" if kind == "list_type" else "a mapping"
        held = _described(root, error["loc"])  # what it holds, as the declaration says
        return f"must be {what}{f' ({held})' if held else ''}, not {type(value).__name__}"
    if kind == "too_short":
        held = _described(root, error["loc"])
        empty = ("must be a non-empty list" if context.get("field_type") == "List" else "must not be empty") + (
            f" ({held})" if held else ""
        )
        return (
            empty
            if context.get("min_length") == 1
            else f"must have {context['min_length']} items, not {context.get('actual_length')}"
        )
    if kind == "too_long":
        return f"must have at most {context['max_length']} items, not {context.get('actual_length')}"
    return error["msg"]  # the declaration's own checks (a parameter's value) say it in these words already


def suffix(error: dict) -> str:
    """The element of a list value a parameter's check names (``[2]``), to add to the field."""
    return (error.get("ctx") or {}).get("at", "")


def declared_keys(root: type, loc: tuple) -> list[str]:
    """The keys the declaration allows in the mapping at ``loc`` (for a close match to a misspelt one)."""
    from pydantic import BaseModel

    node = _unwrapped(declared_at(root, loc))
    return list(node.model_fields) if isinstance(node, type) and issubclass(node, BaseModel) else []


def declared_at(root: type, loc: tuple) -> object:
    """The declared type (with its ``Annotated`` constraints) of the value at ``loc``, or None."""
    import typing

    from pydantic import BaseModel

    from orchestrator.scenario.declaration import PHASE_MODELS

    node: object = root
    for step in loc:
        node = _unwrapped(node)
        if isinstance(node, type) and issubclass(node, BaseModel):
            if step not in node.model_fields:
                return None
            field = node.model_fields[step]
            node = typing.Annotated[(field.annotation, *field.metadata)] if field.metadata else field.annotation
        elif step in PHASE_MODELS:
            node = PHASE_MODELS[step]
        elif typing.get_origin(node) is list:
            node = typing.get_args(node)[0]
        elif typing.get_origin(node) is dict:
            node = typing.get_args(node)[0 if step == "[key]" else 1]
    return node


def _described(root: type, loc: tuple) -> str:
    """The declared description of the field at ``loc`` (its first clause), or ''."""
    import typing

    from pydantic import BaseModel
    from pydantic.fields import FieldInfo

    if not loc or not isinstance(loc[-1], str):
        return ""
    parent = _unwrapped(declared_at(root, loc[:-1]))
    text = ""
    if isinstance(parent, type) and issubclass(parent, BaseModel) and loc[-1] in parent.model_fields:
        text = parent.model_fields[loc[-1]].description or ""
    node = declared_at(root, loc)  # a mapping's value: the description its declared type carries
    while (
        not text and node is not None and (typing.get_origin(node) is typing.Annotated or _unwrapped(node) is not node)
    ):
        if typing.get_origin(node) is typing.Annotated:
            text = next((m.description for m in node.__metadata__ if isinstance(m, FieldInfo) and m.description), "")
            node = typing.get_args(node)[0]
        else:
            node = next(a for a in typing.get_args(node) if a is not type(None))
    declared = _unwrapped(node) if node is not None else None
    if not text and isinstance(declared, type) and issubclass(declared, BaseModel) and declared.__doc__:
        text = declared.__doc__.split(".")[0].split(":")[0]  # a mapping of its own: what its declaration is for
        text = text[0].lower() + text[1:]
    text = text.split(";")[0].split(" (")[0]
    return text if len(text) <= 80 else ""


def _string_rule(node: object) -> tuple[str | None, bool]:
    """The pattern of a declared string, and whether it may not be empty."""
    import typing

    from pydantic import StringConstraints

    pattern, least = None, False
    while True:
        if typing.get_origin(node) is typing.Annotated:
            for constraint in node.__metadata__:
                if isinstance(constraint, StringConstraints):
                    pattern = pattern or constraint.pattern
                    least = least or bool(constraint.min_length)
            node = typing.get_args(node)[0]
        elif _unwrapped(node) is not node:  # X | None
            node = next(a for a in typing.get_args(node) if a is not type(None))
        else:
            return pattern, least


def _unwrapped(node: object) -> object:
    """``X`` of ``Annotated[X, ...]`` and ``X | None``."""
    import types
    import typing

    while True:
        origin = typing.get_origin(node)
        if origin is typing.Annotated:
            node = typing.get_args(node)[0]
        elif origin in (typing.Union, types.UnionType) and type(None) in typing.get_args(node):
            node = next(a for a in typing.get_args(node) if a is not type(None))
        else:
            return node
