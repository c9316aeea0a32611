"""The variables of an FMU as the master sees them: a :class:`Port` per model variable, a :class:`Channel` per FMI
base type of the inputs an instance is set and the outputs it is read, and what a model description says of a
variable (its unit, its bounds, its start value, which inputs its outputs depend on). Nothing here calls an FMU."""

from __future__ import annotations

import ctypes
import math
from dataclasses import dataclass, field
from typing import Any, Callable

#: fmi2Warning: a status above it is a failure (fmpy's rule)
WARNING = 1
#: newDiscreteStates calls of one event iteration (a Model Exchange FMU's, or the master's over a loop) before it
#: counts as not converging
MAX_EVENT_ITERATIONS = 1000
#: the FMI base types in the order their channels are called; an Enumeration travels as an Integer
KINDS = ("Real", "Integer", "Boolean", "String")
BASE_TYPE = {"Real": "Real", "Integer": "Integer", "Enumeration": "Integer", "Boolean": "Boolean", "String": "String"}
#: the buffer of each base type: doubles, and C ints for fmi2Integer and fmi2Boolean (a list of str for String)
TYPECODE = {"Real": "d", "Integer": "i", "Boolean": "i"}
C_TYPE: dict[str, Any] = {"Real": ctypes.c_double, "Integer": ctypes.c_int, "Boolean": ctypes.c_int}


@dataclass
class Port:
    """A variable of the model description, as the master needs it."""

    name: str
    vr: int
    type: str  # Real, Integer, Enumeration, Boolean or String
    causality: str
    variability: str
    minimum: float | None = None  # the model description's min and max (FMI: inclusive), None when not declared
    maximum: float | None = None
    declared_type: str | None = None  # an Enumeration's type name
    items: dict[int, str] = field(default_factory=dict)  # an Enumeration's values and their item names
    # FMI 3.0 (orchestrator.core.fmi.cosim3): the variable's own type (Float32, Int8, ...), and an array element's place in it
    fmi_type: str | None = None
    element: int = 0  # the element's index in the variable's values (0 for a scalar)
    size: int = 1  # the variable's number of values
    array: str | None = None  # the array's name, for an element
    unit: str | None = None  # its unit, or its declared type's (FMI: a variable without one has its type's)


@dataclass
class Channel:
    """The connected inputs (or the read outputs) of one base type of one instance, in buffer order."""

    kind: str
    names: list[str]
    values: Any  # array.array of the kind's C type, or a list of str
    call: Callable[[], int]  # fmi2Set<kind> or fmi2Get<kind> on the buffer; returns the FMI status
    function: str  # the FMI function, for a fault's message
    part: int = 0  # the visit of the instance it belongs to, when an exchange visits it more than once


def port_of(variable: Any) -> Port:
    declared = getattr(variable, "declaredType", None)
    items = {}
    if variable.type == "Enumeration" and declared is not None:
        items = {int(item.value): item.name for item in getattr(declared, "items", [])}
    return Port(
        variable.name,
        variable.valueReference,
        variable.type,
        variable.causality,
        variable.variability,
        bound(variable.min),
        bound(variable.max),
        getattr(declared, "name", None),
        items,
        unit=unit_of(variable),
    )


def unit_of(variable: Any) -> str | None:
    """A model variable's unit: its own, else its declared type's (fmpy reads only the variable's attribute)."""
    return getattr(variable, "unit", None) or getattr(getattr(variable, "declaredType", None), "unit", None)


def feedthrough_inputs(md: Any) -> set[str]:
    """Inputs on which some output depends (FMI: no 'dependencies' attribute means every input), by every name they
    have: the model structure names a variable once, its aliases share its value reference."""

    def key(variable: Any) -> tuple[str, int]:
        return (
            ("", variable.valueReference)
            if md.fmiVersion == "3.0"
            else (BASE_TYPE.get(variable.type, variable.type), variable.valueReference)
        )

    inputs = [v for v in md.modelVariables if v.causality == "input"]
    if any(unknown.dependencies is None for unknown in md.outputs):
        return {v.name for v in inputs}
    used = {key(d) for unknown in md.outputs for d in unknown.dependencies}
    return {v.name for v in inputs if key(v) in used}


def start_value(kind: str, text: Any) -> Any:
    """A model description's start attribute as a value of the type (zero, false or empty when absent)."""
    if kind == "String":
        return "" if text is None else str(text)
    if text is None:
        return 0.0 if kind == "Real" else 0
    if kind == "Boolean":
        return 1 if str(text).strip() in ("true", "1") else 0
    return float(text) if kind == "Real" else int(text)


def bound(value: Any) -> float | None:
    """A min or max attribute of the model description as a number (None when absent or not a number)."""
    try:
        bound = float(value)
    except (TypeError, ValueError):
        return None
    return bound if math.isfinite(bound) else None
