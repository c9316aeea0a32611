"""A value against the port it goes to: whether two ports' types connect (an Integer into a Real, an Enumeration
into an Integer, an FMI 3.0 type into a narrower one), whether a parameter's or start value's number fits the
port's type and declared range, and an array's value spread over its elements."""

from __future__ import annotations

import math
import re
import struct
from typing import Any

from orchestrator.core import limits
from orchestrator.core.fmi.cosim3 import INTEGER_RANGE
from orchestrator.core.fmi.ports import BASE_TYPE, Port
from orchestrator.errors import quote

#: the largest finite Float32
FLOAT32_MAX = 3.4028234663852886e38
#: connections between FMI types that convert (an Integer feeds a Real, as FMI tools allow; an Enumeration is an
#: Integer); same-type connections are always allowed (an Enumeration only to the same enumeration type)
CONVERTS = {("Integer", "Real"), ("Enumeration", "Real"), ("Enumeration", "Integer")}


def elements(ports: dict[str, Port], variable: str) -> list[str]:
    """The ports a name in a connection or a record stands for: itself, or an array's (or a 2.0 vector's) elements,
    ``x[1]`` … ``x[n]`` (``m[1,1]`` … for more dimensions), in order; [] when it is neither."""
    if variable in ports:
        return [variable]
    found = [
        (tuple(int(i) for i in match.group(1).split(",")), name)
        for name in ports
        if (match := re.fullmatch(re.escape(variable) + r"\[(\d+(?:,\d+)*)\]", name))
    ]
    return [name for _, name in sorted(found)]


def type_problem(source: Port, target: Port) -> str | None:
    """Why an output of one type cannot feed an input of another; None when it can."""
    for port in (source, target):
        if port.type not in BASE_TYPE:  # an FMI 3.0 Binary or Clock
            return f"this master does not exchange FMI 3.0 {port.type} variables"
    narrow = integer_range(target)
    wide = integer_range(source)
    if (
        narrow is not None
        and wide is not None
        and target.type == "Integer"
        and not (narrow[0] <= wide[0] and wide[1] <= narrow[1])
    ):
        return (
            f"{source.fmi_type or 'an FMI 2.0 ' + source.type}'s values do not all fit "
            f"{target.fmi_type or 'an FMI 2.0 ' + target.type}"
        )
    if source.type == target.type:
        if source.type == "Enumeration" and source.declared_type != target.declared_type:
            return f"enumerations of different types ({source.declared_type} and {target.declared_type})"
        return None
    if (source.type, target.type) in CONVERTS:
        return None
    return f"{source.type} does not convert to {target.type}"


def integer_range(port: Port) -> tuple[int, int] | None:
    """An Integer's or Enumeration's range of values (an FMI 2.0 one is 32 bits); None for another type."""
    if port.type not in ("Integer", "Enumeration"):
        return None
    return INTEGER_RANGE.get(port.fmi_type or "Int32", INTEGER_RANGE["Int32"])


def fits_float32(value: float) -> bool:
    """Whether a double rounds to a finite Float32 (3.4028235e38, FLT_MAX as printed, does)."""
    try:
        struct.pack("<f", value)
    except OverflowError:
        return False
    return True


def value_problem(port: Port, value: Any) -> str | None:
    if port.type not in BASE_TYPE:
        return f"is an FMI 3.0 {port.type}: this master does not set {port.type} variables"
    if port.causality not in ("parameter", "input") or port.variability == "constant":
        return f"is {a_or_an(port.causality)}, it cannot be set"
    converted = convert(value, port.type)
    if converted is None:
        return f"is {port.type}, not {type(value).__name__} {quote(value)}"
    if port.type == "Real" and not math.isfinite(converted):  # the FMUs refuse it (FMI contract)
        return f"must be a finite number, not {quote(converted)}"
    if port.fmi_type == "Float32" and not fits_float32(converted):
        return f"is an FMI Float32, at most {FLOAT32_MAX:.9g} in magnitude, not {quote(converted)}"
    if port.type in ("Real", "Integer", "Enumeration") and not within(converted, port.minimum, port.maximum):
        return f"must be {range_text(port)} (the FMU's declared range), not {quote(converted)}"
    if port.type in ("Integer", "Enumeration"):
        low, high = (integer_range(port) or limits.FMI_INTEGER) if port.fmi_type else limits.FMI_INTEGER
        if not low <= converted <= high:
            return f"is an FMI {port.fmi_type or 'Integer'}, from {low} to {high}, not {quote(converted)}"
    if port.type == "Enumeration" and port.items and converted not in port.items:
        return f"is an enumeration of {port.declared_type}: one of {sorted(port.items)}, not {quote(converted)}"
    return None


def a_or_an(word: str) -> str:
    return f"an {word}" if word[0] in "aeiou" else f"a {word}"


def within(value: float, minimum: float | None, maximum: float | None) -> bool:
    return (minimum is None or value >= minimum) and (maximum is None or value <= maximum)


def range_text(port: Port) -> str:
    if port.maximum is None:
        return f"at least {port.minimum:g}"
    if port.minimum is None:
        return f"at most {port.maximum:g}"
    return f"from {port.minimum:g} to {port.maximum:g}"


def expand(variable: str, value: Any, ports: dict[str, Port]) -> list[tuple[str, Any]] | str | None:
    """A list value for an array's or a vector's name sets its elements in order: flat, or nested row by row in the
    array's own shape; None when the FMU has no such variable, or why the value does not fit it."""
    if variable in ports:
        return [(variable, value)]
    named = elements(ports, variable)
    if not named:
        return None
    shape = tuple(int(i) for i in re.findall(r"\d+", named[-1][len(variable) :]))  # the last element's indices
    if not isinstance(value, list):
        return f"is an array of {' × '.join(map(str, shape))} ({named[0]} … {named[-1]}): give a list"
    given = shape_of(value)
    flat = list(flatten(value))
    if given is None or (len(given) > 1 and given != shape):
        return f"is {' × '.join(map(str, shape))}; the nested list is not (give it row by row, or flat)"
    if len(flat) != len(named):
        return f"has {len(named)} elements ({named[0]} … {named[-1]}), the list {len(flat)} values"
    return list(zip(named, flat))


def shape_of(value: list) -> tuple[int, ...] | None:
    """A nested list's shape, None when it is not rectangular."""
    if not any(isinstance(item, list) for item in value):
        return (len(value),)
    if not all(isinstance(item, list) for item in value):
        return None
    inner = {shape_of(item) for item in value}
    shape = inner.pop() if len(inner) == 1 else None
    return None if shape is None else (len(value), *shape)


def flatten(value: Any) -> Any:
    for item in value:
        if isinstance(item, list):
            yield from flatten(item)
        else:
            yield item


def convert(value: Any, kind: str) -> Any:
    if kind == "Real" and isinstance(value, (int, float)) and not isinstance(value, bool):
        return float(value)
    if kind in ("Integer", "Enumeration") and isinstance(value, int) and not isinstance(value, bool):
        return value
    if kind in ("Integer", "Enumeration") and isinstance(value, float) and math.isfinite(value) and value.is_integer():
        return int(value)
    if kind == "Boolean" and isinstance(value, bool):
        return value
    if kind == "String" and isinstance(value, str) and "\0" not in value:
        return value
    return None
