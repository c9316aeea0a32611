"""A scenario file merged over the file it ``extends``, and a value set at a dotted path (an override)."""

from __future__ import annotations

from pathlib import Path
from typing import Any

from orchestrator.errors import quote, suggest
from orchestrator.scenario.reading import read_yaml
from orchestrator.scenario.where import ScenarioError
from orchestrator.storage.names import resolved


def read_merged(path: Path, chain: tuple[Path, ...] = ()) -> tuple[dict, tuple[Path, ...]]:
    """The file's mapping merged over the file it ``extends``: mappings merged key by key, lists replaced, except
    ``phases``, merged by name (see :func:`_merge_phases`)."""
    resolved_path = resolved(path)
    if resolved_path in chain:
        raise ScenarioError(path, "extends", "the scenario extends itself through " + " -> ".join(map(str, chain)))
    data = read_yaml(path)
    parent = data.pop("extends", None)
    if parent is None:
        return data, chain + (resolved_path,)
    if not isinstance(parent, str) or not parent:
        raise ScenarioError(path, "extends", "must be the path of another scenario file")
    base, sources = read_merged((path.parent / parent), chain + (resolved_path,))
    return _merge(base, data), sources


def _merge(base: dict, override: dict, where: tuple[str, ...] = ()) -> dict:
    merged = dict(base)
    for key, value in override.items():
        if key == "phases" and isinstance(value, list) and isinstance(base.get(key), list):
            merged[key] = _merge_phases(base[key], value)
        elif isinstance(value, dict) and isinstance(base.get(key), dict):
            merged[key] = _merge(base[key], value, where + (str(key),))
        else:
            merged[key] = value
    if len(where) == 2 and where[0] == "fmus":  # an FMU's source is one choice: a path given replaces a component
        for chosen, other in (("path", "component"), ("component", "path")):
            if chosen in override and other not in override:
                merged.pop(other, None)
        if "path" in override and "fmi" not in override:  # the version a component is built for goes with it
            merged.pop("fmi", None)
    return merged


def _merge_phases(base: list, override: list) -> list:
    """A phase named like an inherited one replaces it in place; the others are appended in order."""
    merged = list(base)
    names = [p.get("name") if isinstance(p, dict) else None for p in merged]
    for phase in override:
        name = phase.get("name") if isinstance(phase, dict) else None
        if name is not None and name in names:
            merged[names.index(name)] = phase
        else:
            merged.append(phase)
            names.append(name)
    return merged


def set_by_path(raw: dict, target: str, value: Any, path: Path | str = "") -> None:
    """Set ``value`` at the dotted ``target`` in a scenario mapping (creating mappings on the way)."""
    parts = target.split(".")
    if parts[0] == "extends":  # merged before any value is set: a value set here would be silently ignored
        raise ScenarioError(
            path,
            target,
            "cannot be set: the file it names is merged in before overrides apply "
            "(write a scenario file that extends the other)",
        )
    node: Any = raw
    for depth, part in enumerate(parts):
        last = depth == len(parts) - 1
        name, index = (
            (part[: part.index("[")], part[part.index("[") + 1 : -1])
            if part.endswith("]") and "[" in part
            else (part, None)
        )
        index = int(index) if index is not None and index.isdigit() else index
        if isinstance(node, list):  # the phases: by name
            match = [p for p in node if isinstance(p, dict) and p.get("name") == name]
            if not match:
                names = [str(p.get("name")) for p in node if isinstance(p, dict)]
                raise ScenarioError(path, target, f"no phase {quote(name)}{suggest(name, names)}")
            node = match[0]
            continue
        if not isinstance(node, dict):
            raise ScenarioError(path, target, f"{quote('.'.join(parts[:depth]))} is not a mapping")
        if index is not None:
            if not isinstance(index, int):
                raise ScenarioError(
                    path, target, f"{quote(name + '[...]')} needs a whole number from 1 in the brackets"
                )
            vector = node.get(name)
            if not isinstance(vector, list) or not 1 <= index <= len(vector):
                raise ScenarioError(path, target, f"{quote(name)} has no element {index}")
            if last:
                vector[index - 1] = value
            else:
                node = vector[index - 1]
            continue
        if last:
            node[name] = value
            if depth == 2 and parts[0] == "fmus" and name in ("path", "component"):  # one source, as extends says
                node.pop("component" if name == "path" else "path", None)
                if name == "path":
                    node.pop("fmi", None)
        else:
            node = node.setdefault(name, {})
