"""A scenario or sweep file read safely: PyYAML's safe loader, within the limits of :mod:`orchestrator.core.limits`."""

from __future__ import annotations

import re
from pathlib import Path
from typing import Any

import yaml

from orchestrator.core import limits as limit_values
from orchestrator.errors import quote
from orchestrator.scenario.where import ScenarioError


def read_yaml(path: Path) -> dict:
    """The mapping of a YAML file, read with the safe loader and within the limits of :mod:`orchestrator.core.limits`:
    size checked before reading, UTF-8 text only, no aliases, bounded nesting, text keys, no key given twice."""
    limit = limit_values.MAX_YAML_BYTES
    try:
        if path.is_dir():
            raise ScenarioError(path, "", "is a folder, not a YAML file")
        size = path.stat().st_size
        if size > limit:
            raise ScenarioError(
                path, "", f"is {size / 2**20:.1f} MiB; a scenario or sweep file may be at most {limit // 2**20} MiB"
            )
        with path.open("rb") as stream:
            data = stream.read(limit + 1)  # a special file may say size 0 and never end
    except FileNotFoundError:
        raise ScenarioError(path, "", "file not found") from None
    except OSError as error:
        raise ScenarioError(path, "", f"cannot read the file ({error.strerror or error})") from None
    if len(data) > limit:
        raise ScenarioError(
            path, "", f"is more than {limit // 2**20} MiB; a scenario or sweep file may be at most that"
        )
    try:
        text = data.decode("utf-8")
    except UnicodeDecodeError as error:
        raise ScenarioError(
            path, "", f"not a text file (byte 0x{data[error.start]:02x} at offset {error.start} is not UTF-8)"
        ) from None
    if "\0" in text:
        raise ScenarioError(path, "", f"not a text file (a NUL byte at offset {text.index(chr(0))})")
    try:
        data = yaml.load(text, Loader=_ScenarioLoader)
    except _DuplicateKey as error:
        raise ScenarioError(path, error.key, f"given twice (lines {error.first} and {error.second})") from None
    except _Refused as error:
        raise ScenarioError(path, "", str(error)) from None
    except yaml.YAMLError as error:
        mark = getattr(error, "problem_mark", None)
        where = f" at line {mark.line + 1}, column {mark.column + 1}" if mark else ""
        problem = getattr(error, "problem", None) or str(error).splitlines()[0]
        raise ScenarioError(path, "", f"not valid YAML{where}: {problem}") from None
    if not isinstance(data, dict):
        raise ScenarioError(path, "", f"a scenario must be a YAML mapping, not {type(data).__name__}")
    return data


class _DuplicateKey(Exception):
    def __init__(self, key: str, first: int, second: int) -> None:
        self.key, self.first, self.second = quote(key, 60).strip("'"), first, second


class _Refused(Exception):
    """YAML the loader does not accept: an alias, nesting too deep, a key that is not text."""


class _ScenarioLoader(yaml.SafeLoader):
    """PyYAML's safe loader, refusing what a scenario never needs and an attacker uses: aliases (an alias bomb
    expands a small file into gigabytes), nesting deeper than MAX_YAML_DEPTH (recursion), keys that are not text,
    and a mapping that gives one key twice (safe_load keeps the last silently). Numbers as YAML 1.2 reads them."""

    def __init__(self, stream) -> None:
        super().__init__(stream)
        self._depth = 0

    def compose_node(self, parent, index):
        if self.check_event(yaml.AliasEvent):
            event = self.peek_event()
            raise _Refused(
                f"line {event.start_mark.line + 1}: YAML aliases (*{quote(event.anchor, 40).strip(chr(39))}) "
                "are not accepted; write the value out"
            )
        self._depth += 1
        try:
            if self._depth > limit_values.MAX_YAML_DEPTH:
                raise _Refused(
                    f"line {self.peek_event().start_mark.line + 1}: nests deeper than "
                    f"{limit_values.MAX_YAML_DEPTH} levels"
                )
            return super().compose_node(parent, index)
        finally:
            self._depth -= 1

    def construct_mapping(self, node, deep=False):
        seen: dict[Any, int] = {}
        for key_node, _ in node.value:
            line = key_node.start_mark.line + 1
            if not isinstance(key_node, yaml.ScalarNode):
                raise _Refused(f"line {line}: a key must be text, not a {key_node.id}")
            key = self.construct_object(key_node, deep=deep)
            if key in seen:
                raise _DuplicateKey(str(key), seen[key], line)
            seen[key] = line
        return super().construct_mapping(node, deep=deep)


# YAML 1.2 (and so an editor's schema check) reads 1e-10 and 1.0e300 as numbers; PyYAML's YAML 1.1 needs a dot and
# a signed exponent (1.0e-10) and gave the text '1e-10' otherwise. Forms with a dot and no exponent are 1.1's own;
# the mantissa holds a digit before any '_' (PyYAML drops the '_': '._e5' would be '.e5', no number).
_ScenarioLoader.add_implicit_resolver(
    "tag:yaml.org,2002:float",
    re.compile(r"^[-+]?(?:[0-9][0-9_]*(?:\.[0-9_]*)?|\.[0-9][0-9_]*)[eE][-+]?[0-9]+$"),
    list("-+0123456789."),
)
