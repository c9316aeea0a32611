"""The words a scenario's declaration is written in: the patterns of names, signals and connections with their
messages, the annotated types (a name, a number, a count, a parameter's value), the validators behind them, and
:class:`Declared`, the base of every declared mapping. :mod:`.declaration` and :mod:`.sweep_declaration` use them."""

from __future__ import annotations

from typing import Annotated, Any, Union

from pydantic import (
    BaseModel,
    BeforeValidator,
    ConfigDict,
    Field,
    PlainValidator,
    StringConstraints,
    WithJsonSchema,
    model_validator,
)
from pydantic_core import PydanticCustomError

from orchestrator.core import limits as limit_values
from orchestrator.errors import quote
from orchestrator.storage.names import NAME
from orchestrator.storage.names import RULE as NAME_RULE

#: the patterns of the declared strings, each with what its message says a value must be
NAME_PATTERN = rf"^{NAME.pattern}$"
PNG_PATTERN = r"^[A-Za-z0-9_-][A-Za-z0-9._-]{0,59}\.png$"
IDENTIFIER_PATTERN = r"^[A-Za-z_][A-Za-z0-9_]*$"  # ASCII: the same in pydantic's, Python's and an editor's regex
SIGNAL_PATTERN = r"^[A-Za-z_][A-Za-z0-9_]*\.\S+$"
CONNECTION_PATTERN = r"^\s*[A-Za-z_][A-Za-z0-9_]*\.\S+\s*->\s*[A-Za-z_][A-Za-z0-9_]*\.\S+\s*$"
TEXT_PATTERN = r"^[^\x00]*$"
PATTERN_MESSAGES = {
    NAME_PATTERN: f"must be a name of {NAME_RULE}",
    PNG_PATTERN: f"must be a PNG file name ({NAME_RULE})",
    IDENTIFIER_PATTERN: "an instance name must be an identifier (letters, digits, '_')",
    SIGNAL_PATTERN: "must be 'instance.variable'",
    CONNECTION_PATTERN: "must read 'source.output -> target.input'",
    TEXT_PATTERN: "must not hold a NUL character",
}

Name = Annotated[str, StringConstraints(pattern=NAME_PATTERN)]
Text = Annotated[str, StringConstraints(min_length=1, pattern=TEXT_PATTERN)]
Signal = Annotated[str, StringConstraints(max_length=200, pattern=SIGNAL_PATTERN)]
Identifier = Annotated[str, StringConstraints(pattern=IDENTIFIER_PATTERN)]
Number = Annotated[float, Field(allow_inf_nan=False)]
Positive = Annotated[float, Field(gt=0.0, allow_inf_nan=False)]
NotNegative = Annotated[float, Field(ge=0.0, allow_inf_nan=False)]


def _whole_float(value: Any) -> Any:
    """2.0 as 2: JSON Schema's integer is any number without a fraction (and YAML's 1e6 is a float); 2.5 stays for
    the integer check to refuse."""
    if type(value) is float and value.is_integer():  # finite: the bounds then say what is too large
        return int(value)
    return value


#: a whole number may be given as a float without a fraction (JSON Schema's "integer"): after its bounds, so that
#: they stay the schema's minimum and maximum
WHOLE = BeforeValidator(_whole_float)
Count = Annotated[int, Field(ge=1, le=limit_values.FMI_INTEGER[1]), WHOLE]


def _parameter_value(value: Any, at: str = "") -> Any:
    """A parameter's value: a boolean, a text, a number (whole numbers stay whole, up to FMI 3.0's 64 bits), or a
    list of numbers (a vector, or an FMI 3.0 array row by row). Its FMI type is checked when the FMU is open."""
    if type(value) is float and value - value == 0.0:  # a finite number (inf - inf and nan - nan are nan)
        return value
    if type(value) is list and value and all(type(v) is float and v - v == 0.0 for v in value):
        return value  # a vector of finite numbers, the common case, at the cost of one pass
    if isinstance(value, bool):
        return value
    if isinstance(value, str):
        if "\0" in value:
            raise PydanticCustomError(
                "text", "must not hold a NUL character, not {value}", {"value": quote(value), "at": at}
            )
        return value
    if isinstance(value, int) and abs(value) <= limit_values.FMI3_INTEGER_MAGNITUDE:
        return value
    if isinstance(value, (int, float)):
        problem = number_problem(value)
        if problem:
            raise PydanticCustomError("number", problem, {"at": at})
        return float(value)
    if (
        isinstance(value, list)
        and value
        and all(isinstance(v, (list, int, float)) and not isinstance(v, bool) for v in value)
    ):
        return [
            _parameter_value(v, f"{at}[{i + 1}]")
            if isinstance(v, list) or isinstance(v, int) and abs(v) > 2**53
            else _parameter_value(float(v) if isinstance(v, int) else v, f"{at}[{i + 1}]")
            for i, v in enumerate(value)
        ]
    raise PydanticCustomError(
        "parameter",
        "must be a number, string, boolean or list of numbers, not {value}",
        {"value": quote(value), "at": at},
    )


def number_problem(value: Any) -> str | None:
    """Why ``value`` is not a finite number (a message's text), or None."""
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        return f"must be a number, not {quote(value)}"
    try:
        value = float(value)
    except OverflowError:
        return f"is too large ({quote(value)})"
    return None if abs(value) < float("inf") else f"must be finite, not {value}"


def check_parameter(value: Any) -> Any:
    return _parameter_value(value)  # one argument: pydantic passes a ValidationInfo to a function that takes two


ParameterValue = Annotated[
    Any,
    PlainValidator(check_parameter),
    WithJsonSchema(
        {
            "anyOf": [
                {"type": "number"},
                {"type": "boolean"},
                {"type": "string"},
                {
                    "type": "array",
                    "minItems": 1,
                    "items": {
                        "anyOf": [  # a vector, or a matrix row by row
                            {"type": "number"},
                            {"type": "array", "minItems": 1, "items": {"type": "number"}},
                        ]
                    },
                },
            ],
            "description": "a number, a boolean, a text, or a list of numbers (a vector; an FMI 3.0 array row by row); "
            "checked against the variable's FMI type when the FMU is open",
        }
    ),
]
Parameters = Annotated[dict[str, ParameterValue], Field(description="variable name → value")]
InstanceParameters = Annotated[
    dict[Identifier, Union[Parameters, None]],
    Field(description="instance → {variable: value}, over the instances' own parameters"),
]


def unit(text: str, symbol: str, **extra: Any) -> Any:
    """A Field whose description ends with its unit, and whose schema says the unit."""
    return Field(description=f"{text} ({symbol})", json_schema_extra={"unit": symbol}, **extra)


class Declared(BaseModel):
    """A mapping of a scenario file: strict types, no key but the declared ones. A key given as null is absent
    where null may stand for it (a key declared ``X | None``: no value; a required key: missing); elsewhere null is
    a value of the wrong type, as before. A key that is not text is read as its text (``5:`` is the key '5')."""

    model_config = ConfigDict(strict=True, extra="forbid", frozen=True)

    @model_validator(mode="before")
    @classmethod
    def _null_is_absent(cls, data: Any) -> Any:
        if not isinstance(data, dict):
            return data
        absent = _absent_when_null(cls)
        return {
            key if isinstance(key, str) else str(key): value
            for key, value in data.items()
            if not (value is None and key in absent)
        }


def _absent_when_null(model: type[BaseModel]) -> frozenset[str]:
    """The fields of ``model`` for which null means absent: the required ones and those that may be None."""
    import types
    import typing

    if model not in _ABSENT:
        _ABSENT[model] = frozenset(
            name
            for name, info in model.model_fields.items()
            if info.is_required()
            or typing.get_origin(info.annotation) in (typing.Union, types.UnionType)
            and type(None) in typing.get_args(info.annotation)
        )
    return _ABSENT[model]


_ABSENT: dict[type, frozenset[str]] = {}
