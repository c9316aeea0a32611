"""Where a scenario's problem is (:class:`ScenarioError`: the file and the field; :class:`Where`: the file, to name
in each message), and the checks every part of a scenario shares: a signal's text, an instance that must be
declared, a layer of instances' parameters."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

from orchestrator.errors import InputError, quote, suggest
from orchestrator.scenario.types import (
    Signal,
)


class ScenarioError(InputError):
    """A problem in a scenario file, with the file and the field it concerns."""

    def __init__(self, path: Path | str, field_name: str, message: str) -> None:
        field_name = field_name if len(field_name) <= 100 else field_name[:97] + "..."  # a field may be a user's key
        self.path, self.field, self.message = str(path), field_name, message
        super().__init__(f"{path}: {field_name}: {message}" if field_name else f"{path}: {message}")


@dataclass(frozen=True)
class Where:
    """The file a scenario came from, the files it extends, and the results root its SCENARIO/FIT names are in."""

    path: Path
    sources: tuple[Path, ...]
    results: Path

    def fail(self, field_name: str, message: str) -> ScenarioError:
        return ScenarioError(self.path, field_name, message)


def signal(text: str) -> Signal:
    instance, variable = text.split(".", 1)
    return Signal(instance, variable)


def known(instance: str, fmus: dict, field_name: str, where: Where, text: str = "") -> None:
    """``instance`` must be one of the scenario's FMU instances (``text``: the connection it is named in)."""
    if instance not in fmus:
        said = f"{quote(text)}: " if text else ""
        raise where.fail(field_name, f"{said}no FMU instance {quote(instance)}{suggest(instance, list(fmus))}")


def parameters(layer: dict | None, field_name: str, fmus: dict, where: Where) -> dict[str, dict]:
    """A phase's or a run's ``{instance: {variable: value}}``, each instance one of the scenario's."""
    for instance in layer or {}:
        if instance not in fmus:
            raise where.fail(f"{field_name}.{instance}", f"no such FMU instance{suggest(instance[:100], list(fmus))}")
    return {instance: dict(values or {}) for instance, values in (layer or {}).items()}
