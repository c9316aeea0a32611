"""Scenario files: YAML read with the safe loader, merged with the file they extend, validated into dataclasses.

A scenario names FMU instances (a component to build, or an FMU file), their parameters, the connections between
their ports, the time grid, the master algorithm, the signals to record, the metrics and the phases of the pipeline.
Every problem is a :class:`ScenarioError` that names the file and the field. See ``scenarios/README.md``.
"""

from __future__ import annotations

import difflib
import math
import re
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import yaml

from . import limits as limit_values
from .errors import InputError, quote
from .names import RULE as _NAME_RULE, name_problem, resolved

ALGORITHMS = ("gauss-seidel", "jacobi")
PHASE_KINDS = ("simulate", "fit")
COMPONENTS = ("arm", "human", "estimator", "controller", "human_full", "sensor")
#: the FMI versions a component is built for (``fmi``): 2.0, the default, and 3.0
FMI_VERSIONS = (2, 3)
_CONNECTION = re.compile(r"^\s*(?P<src>[A-Za-z_][\w]*)\.(?P<out>\S+)\s*->\s*(?P<dst>[A-Za-z_][\w]*)\.(?P<inp>\S+)\s*$")
_SIGNAL = re.compile(r"^(?P<instance>[A-Za-z_]\w*)\.(?P<variable>\S+)$")


class ScenarioError(InputError):
    """A problem in a scenario file, with the file and the field it concerns."""

    def __init__(self, path: Path | str, field_name: str, message: str) -> None:
        field_name = field_name if len(field_name) <= 100 else field_name[:97] + "..."  # a field may be a user's key
        self.path, self.field, self.message = str(path), field_name, message
        super().__init__(f"{path}: {field_name}: {message}" if field_name else f"{path}: {message}")


def suggest(word: str, choices: list[str] | tuple[str, ...]) -> str:
    """' (did you mean X?)' when a close match exists, else ''."""
    close = difflib.get_close_matches(word, list(choices), n=1, cutoff=0.6)
    return f" (did you mean '{close[0]}'?)" if close else ""


#: figure kind → (default file name, the paper's figure a title cites; none unless the scenario's report says so in
#: ``paper_figures``: only case 1 and case 2 reproduce the paper's figures)
FIGURES: dict[str, tuple[str, str | None]] = {
    "impedance_trajectory": ("fig3_impedance_trajectory.png", None),
    "impedance_force": ("fig4_impedance_force.png", None),
    "proposed_trajectory": ("fig5_proposed_trajectory.png", None),
    "proposed_force": ("fig6_proposed_force.png", None),
    "force_comparison": ("force_comparison.png", None),
}


@dataclass(frozen=True)
class Signal:
    """``instance.variable``."""

    instance: str
    variable: str

    def __str__(self) -> str:
        return f"{self.instance}.{self.variable}"


@dataclass(frozen=True)
class Connection:
    source: Signal
    target: Signal
    text: str  # as written, for messages
    #: its place in the scenario's list (1-based), kept by each element of a whole array's connection; 0: unknown
    index: int = field(default=0, compare=False)

    @classmethod
    def from_text(cls, text: str) -> Connection:
        """``source.output -> target.input`` as written, unchecked (the scenario loader checks what a user writes;
        this is for the code and the tests that build a system themselves)."""
        source, target = (part.strip() for part in text.split("->"))
        return cls(Signal(*source.split(".", 1)), Signal(*target.split(".", 1)), text)


#: the FMI interfaces an FMU may run through (``run_as``), and the integrators of a Model Exchange FMU
RUN_AS = ("co-simulation", "model-exchange")
INTEGRATORS = ("cvode", "euler")


@dataclass(frozen=True)
class Integration:
    """How the master integrates a Model Exchange FMU between communication points: fmpy's CVode (SUNDIALS, BDF,
    variable step, roots for state events) or its fixed-step forward Euler. None fields take fmpy's defaults, as
    ``simulate_fmu`` does: a relative tolerance of 1e-5, a largest step of a fiftieth of the run, an Euler step of
    one communication step."""

    method: str = "cvode"
    step: float | None = None  # euler: the integration step (the communication step a whole multiple of it)
    tolerance: float | None = None  # cvode: relative tolerance
    max_step: float | None = None  # cvode: the largest internal step


@dataclass(frozen=True)
class FmuRef:
    """An instance's FMU: a component of this project to build, or an FMU file."""

    component: str | None
    path: Path | None
    parameters: dict[str, Any]
    interface: str | Path | None = None  # a component or FMU file whose inputs and outputs this FMU must offer
    run_as: str | None = None  # the FMI interface: co-simulation, model-exchange; None: co-simulation if it has one
    integration: Integration | None = None  # a Model Exchange FMU's integrator (None: the defaults)
    fmi: int = 2  # a component's FMI version, as it is built (python -m fmus build --fmi 3); a file says its own


@dataclass(frozen=True)
class Run:
    """One simulation of a phase, with its own parameter overrides."""

    name: str
    parameters: dict[str, dict[str, Any]]


@dataclass(frozen=True)
class SimulatePhase:
    name: str
    parameters: dict[str, dict[str, Any]]
    runs: tuple[Run, ...]
    stop: float | None
    network_from: str | None  # name of a fit phase whose network the estimator loads
    network_instance: str
    network_file: Path | None = None  # or a network file trained before (relative to the scenario file)


@dataclass(frozen=True)
class FitPhase:
    name: str
    data: tuple[str, ...]
    inputs: dict[str, Signal]  # network input name → recorded signal
    target: Signal
    nodes_per_input: int
    width_scale: float
    margin: float
    method: str
    ridge: float
    epochs: int
    target_mse: float
    decimate: int
    skip: float  # seconds at the start of each run left out of the data
    model: str = "network"  # 'network': the paper's RBF network; 'limb': the limb model of eq. (8) and its observer
    target_derivatives: tuple[Signal, Signal] | None = None  # ẋ_Hd and ẍ_Hd (model 'limb')

    @property
    def signals(self) -> list[tuple[str, Signal]]:
        """Every recorded signal the fit reads, with the field that names it."""
        named = [(f"inputs.{k}", v) for k, v in self.inputs.items()] + [("target", self.target)]
        if self.target_derivatives is not None:
            named += [(f"target_derivatives[{i + 1}]", d) for i, d in enumerate(self.target_derivatives)]
        return named

    @property
    def estimator_inputs(self) -> tuple[str, ...]:
        """The inputs the estimator reads with what this fit writes."""
        return ("f", "x") if self.model == "limb" else tuple(self.inputs)


#: the inputs of a limb fit: eq. (8)'s force and motion along the axis
LIMB_FIT_INPUTS = ("f", "x", "x_dot", "x_ddot")


Phase = SimulatePhase | FitPhase


@dataclass(frozen=True)
class MetricsSpec:
    window: tuple[float, float]
    force: Signal
    position: Signal
    velocity: Signal
    intention: Signal
    estimate: Signal | None
    omega: float | None  # frequency of the lag fit; None: the dominant one of the intention
    outside: Signal | None = None  # 1 while the estimator's inputs are outside its trained region
    max_force: float = 140.0  # N, the safety check's force limit (ISO/TS 15066, hand, quasi-static contact)
    max_power: float = 80.0  # W, the safety check's power limit (ISO 10218-1:2011, 5.10.5)


@dataclass(frozen=True)
class Report:
    """Which phases the metrics compare, and the figures to draw."""

    impedance: str | None
    proposed: str | None
    proposed_adaptive: str | None
    figures: dict[str, str]
    paper_figures: dict[str, str | None] = field(default_factory=dict)  # kind → the paper's figure, or None
    cases: dict[str, tuple[str, str]] = field(default_factory=dict)  # further comparisons: name → (impedance, proposed)


@dataclass(frozen=True)
class ScenarioLimits:
    """What one run may ask for (see :mod:`orchestrator.limits`); a scenario's ``limits:`` raises them."""

    max_steps: int = limit_values.MAX_STEPS
    max_recorded_values: int = limit_values.MAX_RECORDED_VALUES
    max_fmu_bytes: int = limit_values.MAX_FMU_BYTES
    max_fmu_entries: int = limit_values.MAX_FMU_ENTRIES


@dataclass(frozen=True)
class Scenario:
    path: Path
    name: str
    step: float
    start: float
    stop: float
    algorithm: str
    order: tuple[str, ...] | None
    fmus: dict[str, FmuRef]
    connections: tuple[Connection, ...]
    record: tuple[Signal, ...]
    record_every: int
    metrics: MetricsSpec | None
    phases: tuple[Phase, ...]
    report: Report
    description: str = ""
    sources: tuple[Path, ...] = field(default=())
    limits: ScenarioLimits = field(default_factory=ScenarioLimits)
    results: Path = Path("results")  # the results root: its default output folder is results/<name>

    @property
    def steps(self) -> int:
        return steps_between(self.start, self.stop, self.step)

    def stop_of(self, phase: "SimulatePhase") -> float:
        """When the runs of a simulate phase stop."""
        return phase.stop if phase.stop is not None else self.stop


def steps_between(start: float, stop: float, step: float, limit: int | None = None) -> int:
    """The whole number of steps from start to stop; refuses a step that does not divide the interval, and more
    than ``limit`` steps (checked before anything is rounded, so that 1e308 steps is a message, not an overflow)."""
    ratio = (stop - start) / step
    if not math.isfinite(ratio) or (limit is not None and ratio > limit + 0.5):
        raise ValueError(f"{ratio:.3g} steps of {step:g} s from {start:g} to {stop:g} s are more than the limit of "
                         f"{limit or 0:.3g} steps per run (limits.max_steps)")  # fmt: skip
    n = round(ratio)
    if n < 1 or abs(n * step - (stop - start)) > 1e-9 * max(1.0, abs(stop - start)):
        raise ValueError(f"step {step} does not divide the interval [{start}, {stop}] into whole steps")
    return n


# ---------------------------------------------------------------------------------------------------------------
# reading
# ---------------------------------------------------------------------------------------------------------------

TOP_KEYS = ("name", "description", "extends", "step", "start", "stop", "algorithm", "order", "fmus", "connections",
            "record", "record_every", "metrics", "phases", "report", "limits")  # fmt: skip


#: where results go, and other scenarios' results are found, unless --results says otherwise
DEFAULT_RESULTS = Path("results")


def shipped_scenarios() -> Path:
    """The folder of the scenarios that ship with phri-cosim: package data of an installed wheel
    (``orchestrator.shipped``), or the checkout's ``scenarios/`` folder (an editable install)."""
    checkout = Path(__file__).resolve().parents[1] / "scenarios"
    if checkout.is_dir():
        return checkout
    import orchestrator.shipped as shipped  # a namespace package of data files in the wheel

    return Path(next(iter(shipped.__path__)))


def find_scenario(argument: Path) -> Path:
    """The scenario file a command names: the path itself, or, when no such file exists and the argument is a bare
    name (``case1`` or ``case1.yaml``), the shipped scenario of that name."""
    if argument.exists() or argument.parent != Path("."):
        return argument
    for candidate in (argument, argument.with_suffix(".yaml")):
        shipped = shipped_scenarios() / candidate
        if shipped.is_file():
            return shipped
    return argument


def load(path: str | Path, overrides: dict[str, Any] | None = None, results: Path = DEFAULT_RESULTS) -> Scenario:
    """Read, merge and validate a scenario; raise :class:`ScenarioError` on the first problem.

    ``overrides`` set values by dotted path in the merged file before it is validated, e.g.
    ``phases.predict.parameters.human.stiffness_scale`` or ``fmus.controller.parameters.x_0[2]`` (a phase is found
    by its name, ``[k]`` is the k-th element of a list, from 1): what a sweep varies.
    """
    path = Path(path)
    raw, sources = _read_merged(path, ())
    return from_raw(path, raw, sources, overrides, results)


def read_raw(path: str | Path) -> tuple[dict, tuple[Path, ...]]:
    """The merged mapping of a scenario file and the files it was read from, not yet validated."""
    return _read_merged(Path(path), ())


def from_raw(path: str | Path, raw: dict, sources: tuple[Path, ...], overrides: dict[str, Any] | None = None,
             results: Path = DEFAULT_RESULTS) -> Scenario:  # fmt: skip
    """Validate a merged mapping (a copy, with the overrides set) into a :class:`Scenario`."""
    import copy

    raw = copy.deepcopy(raw) if overrides else raw
    for target, value in (overrides or {}).items():
        set_by_path(raw, target, value, path)
    return _Validator(Path(path), sources, results).scenario(raw)


def set_by_path(raw: dict, target: str, value: Any, path: Path | str = "") -> None:
    """Set ``value`` at the dotted ``target`` in a scenario mapping (creating mappings on the way)."""
    parts = target.split(".")
    node: Any = raw
    for depth, part in enumerate(parts):
        last = depth == len(parts) - 1
        name, index = (part[: part.index("[")], part[part.index("[") + 1: -1]) if part.endswith("]") and "[" in part \
            else (part, None)  # fmt: skip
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
                raise ScenarioError(path, target, f"{quote(name + '[...]')} needs a whole number from 1 in the brackets")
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
        else:
            node = node.setdefault(name, {})


def _read_yaml(path: Path) -> dict:
    """The mapping of a YAML file, read with the safe loader and within the limits of :mod:`orchestrator.limits`:
    size checked before reading, UTF-8 text only, no aliases, bounded nesting, text keys, no key given twice."""
    limit = limit_values.MAX_YAML_BYTES
    try:
        if path.is_dir():
            raise ScenarioError(path, "", "is a folder, not a YAML file")
        size = path.stat().st_size
        if size > limit:
            raise ScenarioError(path, "", f"is {size / 2**20:.1f} MiB; a scenario or sweep file may be at most "
                                          f"{limit // 2**20} MiB")  # fmt: skip
        with path.open("rb") as stream:
            data = stream.read(limit + 1)  # a special file may say size 0 and never end
    except FileNotFoundError:
        raise ScenarioError(path, "", "file not found") from None
    except OSError as error:
        raise ScenarioError(path, "", f"cannot read the file ({error.strerror or error})") from None
    if len(data) > limit:
        raise ScenarioError(path, "", f"is more than {limit // 2**20} MiB; a scenario or sweep file may be at most that")
    try:
        text = data.decode("utf-8")
    except UnicodeDecodeError as error:
        raise ScenarioError(path, "", f"not a text file (byte 0x{data[error.start]:02x} at offset {error.start} is not "
                                      "UTF-8)") from None  # fmt: skip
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
    and a mapping that gives one key twice (safe_load keeps the last silently)."""

    def __init__(self, stream) -> None:
        super().__init__(stream)
        self._depth = 0

    def compose_node(self, parent, index):
        if self.check_event(yaml.AliasEvent):
            event = self.peek_event()
            raise _Refused(f"line {event.start_mark.line + 1}: YAML aliases (*{quote(event.anchor, 40).strip(chr(39))}) "
                           "are not accepted; write the value out")  # fmt: skip
        self._depth += 1
        try:
            if self._depth > limit_values.MAX_YAML_DEPTH:
                raise _Refused(f"line {self.peek_event().start_mark.line + 1}: nests deeper than "
                               f"{limit_values.MAX_YAML_DEPTH} levels")  # fmt: skip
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


def _read_merged(path: Path, chain: tuple[Path, ...]) -> tuple[dict, tuple[Path, ...]]:
    """The file's mapping merged over the file it ``extends``: mappings merged key by key, lists replaced, except
    ``phases``, merged by name (see :func:`_merge_phases`)."""
    resolved_path = resolved(path)
    if resolved_path in chain:
        raise ScenarioError(path, "extends", "the scenario extends itself through " + " -> ".join(map(str, chain)))
    data = _read_yaml(path)
    parent = data.pop("extends", None)
    if parent is None:
        return data, chain + (resolved_path,)
    if not isinstance(parent, str) or not parent:
        raise ScenarioError(path, "extends", "must be the path of another scenario file")
    base, sources = _read_merged((path.parent / parent), chain + (resolved_path,))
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


class _Validator:
    """Turns the merged mapping into a :class:`Scenario`, naming the field of every problem."""

    def __init__(self, path: Path, sources: tuple[Path, ...], results: Path = DEFAULT_RESULTS) -> None:
        self.path = path
        self.sources = sources
        self.results = Path(results)
        self.limits = ScenarioLimits()

    def fail(self, field_name: str, message: str) -> ScenarioError:
        return ScenarioError(self.path, field_name, message)

    # -- typed getters --------------------------------------------------------------------------------------------

    def keys(self, mapping: Any, allowed: tuple[str, ...], where: str, required: tuple[str, ...] = ()) -> dict:
        if not isinstance(mapping, dict):
            raise self.fail(where or "(top level)", f"must be a mapping, not {type(mapping).__name__}")
        for key in mapping:
            if key not in allowed:
                raise self.fail(_join(where, str(key)), f"unknown key{suggest(str(key), allowed)}")
        for key in required:
            if mapping.get(key) is None:  # absent, or given as null
                raise self.fail(_join(where, key), "missing (required)")
        return mapping

    def number(self, value: Any, where: str, positive: bool = False, minimum: float | None = None) -> float:
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise self.fail(where, f"must be a number, not {quote(value)}")
        try:
            value = float(value)
        except OverflowError:
            raise self.fail(where, f"is too large ({quote(value)})") from None
        if not math.isfinite(value):
            raise self.fail(where, f"must be finite, not {value}")
        if positive and value <= 0.0:
            raise self.fail(where, f"must be positive, not {value:g}")
        if minimum is not None and value < minimum:
            raise self.fail(where, f"must be at least {minimum:g}, not {value:g}")
        return value

    def integer(self, value: Any, where: str, minimum: int = 1, maximum: int = limit_values.FMI_INTEGER[1]) -> int:
        if isinstance(value, bool) or not isinstance(value, int):
            raise self.fail(where, f"must be a whole number, not {quote(value)}")
        if value < minimum:
            raise self.fail(where, f"must be at least {minimum}, not {quote(value)}")
        if value > maximum:
            raise self.fail(where, f"must be at most {maximum}, not {quote(value)}")
        return value

    def text(self, value: Any, where: str, choices: tuple[str, ...] | None = None) -> str:
        if not isinstance(value, str) or not value:
            raise self.fail(where, f"must be a non-empty string, not {quote(value)}")
        if "\0" in value:
            raise self.fail(where, f"must not hold a NUL character, not {quote(value)}")
        if choices is not None and value not in choices:
            raise self.fail(where, f"must be one of {', '.join(choices)}, not {quote(value)}{suggest(value, choices)}")
        return value

    def name(self, value: Any, where: str) -> str:
        """A name that becomes a file or folder name (see :mod:`orchestrator.names`)."""
        problem = name_problem(value)
        if problem:
            raise self.fail(where, f"{problem}, not {quote(value)}")
        return value

    def signal(self, value: Any, where: str) -> Signal:
        match = _SIGNAL.match(value) if isinstance(value, str) and len(value) <= 200 else None
        if not match:
            raise self.fail(where, f"must be 'instance.variable', not {quote(value)}")
        return Signal(match["instance"], match["variable"])

    def parameter_value(self, value: Any, where: str) -> Any:
        if isinstance(value, bool):
            return value
        if isinstance(value, str):
            if "\0" in value:
                raise self.fail(where, f"must not hold a NUL character, not {quote(value)}")
            return value
        if isinstance(value, (int, float)):
            return self.whole_or_number(value, where)
        if isinstance(value, list) and _numbers_only(value):  # a vector, or an FMI 3.0 array row by row
            # whole numbers beyond a double's 2^53 stay whole (an FMI 3.0 Int64 array's); the others convert exactly
            return [self.parameter_value(v, f"{where}[{i + 1}]") if isinstance(v, list) or
                    isinstance(v, int) and abs(v) > 2**53 else self.number(v, f"{where}[{i + 1}]")
                    for i, v in enumerate(value)]  # fmt: skip
        raise self.fail(where, f"must be a number, string, boolean or list of numbers, not {quote(value)}")

    def whole_or_number(self, value: int | float, where: str) -> int | float:
        """Whole numbers stay whole (an Integer parameter takes them exactly, up to FMI 3.0's 64 bits; a Real one
        converts them); anything else is a checked number."""
        if isinstance(value, int) and abs(value) <= limit_values.FMI3_INTEGER_MAGNITUDE:
            return value
        return self.number(value, where)

    def parameters(self, value: Any, where: str, instances: dict | None = None) -> dict[str, dict[str, Any]]:
        """``{instance: {variable: value}}``."""
        if value is None:
            return {}
        if not isinstance(value, dict):
            raise self.fail(where, "must map instance names to parameter mappings")
        result = {}
        for instance, values in value.items():
            if instances is not None and instance not in instances:
                raise self.fail(_join(where, str(instance)), f"no such FMU instance{suggest(str(instance)[:100], list(instances))}")
            result[instance] = self.instance_parameters(values, _join(where, str(instance)))
        return result

    def instance_parameters(self, value: Any, where: str) -> dict[str, Any]:
        if value is None:
            return {}
        if not isinstance(value, dict):
            raise self.fail(where, "must map parameter names to values")
        return {str(k): self.parameter_value(v, _join(where, str(k))) for k, v in value.items()}

    # -- sections -------------------------------------------------------------------------------------------------

    def scenario(self, raw: dict) -> Scenario:
        self.keys(raw, TOP_KEYS, "", required=("name", "step", "stop", "fmus", "connections"))
        name = self.name(raw["name"], "name")  # it names the results folder
        self.limits = self.scenario_limits(raw.get("limits"))
        step = self.number(raw["step"], "step", positive=True)
        start = self.number(raw.get("start", 0.0), "start")
        stop = self.number(raw["stop"], "stop")
        if stop <= start:
            raise self.fail("stop", f"must be after start ({start:g}), not {stop:g}")
        try:
            steps = steps_between(start, stop, step, self.limits.max_steps)
        except ValueError as error:
            raise self.fail("step", str(error)) from None
        algorithm = self.text(raw.get("algorithm", "gauss-seidel"), "algorithm", ALGORITHMS)
        fmus = self.fmus(raw["fmus"])
        order = None
        if raw.get("order") is not None:
            if not isinstance(raw["order"], list):
                raise self.fail("order", "must be a list of instance names")
            order = tuple(self.text(v, f"order[{i + 1}]", tuple(fmus)) for i, v in enumerate(raw["order"]))
            if sorted(order) != sorted(fmus):
                raise self.fail("order", f"must name every instance exactly once: {', '.join(fmus)}")
        connections = self.connections(raw["connections"], fmus)
        record = self.record(raw.get("record", []), fmus)
        record_every = self.integer(raw.get("record_every", 1), "record_every")
        phases = self.phases(raw.get("phases"), fmus, stop, start, step)
        longest = max([steps] + [steps_between(start, p.stop, step) for p in phases
                                 if isinstance(p, SimulatePhase) and p.stop is not None])  # fmt: skip
        if record_every > longest:
            raise self.fail("record_every", f"must be at most the steps of the longest run ({longest}), not "
                                            f"{record_every}")  # fmt: skip
        values = (longest // record_every + 1) * len(record)
        if values > self.limits.max_recorded_values:
            raise self.fail("record", f"{len(record)} signals every {record_every} step(s) over {longest} steps are "
                                      f"{values:.3g} values per run, more than the limit "
                                      f"{self.limits.max_recorded_values:.3g} (limits.max_recorded_values)")  # fmt: skip
        metrics = self.metrics(raw["metrics"], fmus, start, stop) if raw.get("metrics") is not None else None
        report = self.report(raw.get("report"), phases)
        self.check_timing(phases, metrics, report, start, stop, step)
        recorded = {str(s) for s in record}
        for phase in phases:
            if isinstance(phase, FitPhase):
                for key, signal in phase.signals:
                    where = f"phases.{phase.name}.{key}"
                    if str(signal) not in recorded:
                        raise self.fail(where, f"{signal} is not recorded: add it to 'record'")
        if metrics is not None:
            for key in ("force", "position", "velocity", "intention", "estimate", "outside"):
                signal = getattr(metrics, key)
                if signal is not None and str(signal) not in recorded:
                    raise self.fail(f"metrics.{key}", f"{signal} is not recorded: add it to 'record'")
        if (report.impedance or report.proposed or report.cases) and metrics is None:
            raise self.fail("metrics", "missing: the report compares phases, so the metrics must name their signals")
        description = raw.get("description", "")
        if not isinstance(description, str):
            raise self.fail("description", "must be a string")
        return Scenario(self.path, name, step, start, stop, algorithm, order, fmus, connections, record, record_every,
                        metrics, phases, report, description, self.sources, self.limits, self.results)  # fmt: skip

    def scenario_limits(self, raw: Any) -> ScenarioLimits:
        if raw is None:
            return ScenarioLimits()
        self.keys(raw, limit_values.SCENARIO_LIMITS, "limits")
        return ScenarioLimits(**{key: self.integer(value, f"limits.{key}", maximum=10**15) for key, value in raw.items()})

    def check_timing(self, phases: tuple, metrics: "MetricsSpec | None", report: "Report", start: float, stop: float,
                     step: float) -> None:  # fmt: skip
        """What only the whole scenario tells: the metrics window inside the runs it measures, and a fit's ``skip``
        shorter than every run it trains on."""
        ends = {p.name: (p.stop if p.stop is not None else stop) for p in phases if isinstance(p, SimulatePhase)}
        if metrics is not None:
            t0, t1 = metrics.window
            measured = [getattr(report, key) for key in ("impedance", "proposed", "proposed_adaptive")]
            for name in measured + [phase for pair in report.cases.values() for phase in pair]:
                if name is not None and not (start <= t0 and t1 <= ends[name] + 1e-9 * max(1.0, abs(ends[name]))):
                    raise self.fail("metrics.window", f"[{t0:g}, {t1:g}] s is not inside the runs of phase "
                                                      f"{quote(name)} ({start:g} to {ends[name]:g} s)")  # fmt: skip
        for phase in phases:
            if isinstance(phase, FitPhase):
                for data in phase.data:
                    length = ends[data] - start
                    if phase.skip >= length:
                        raise self.fail(f"phases.{phase.name}.skip", f"{phase.skip:g} s leaves nothing of the "
                                                                     f"{length:g} s runs of phase {quote(data)}")  # fmt: skip

    def fmus(self, raw: Any) -> dict[str, FmuRef]:
        if not isinstance(raw, dict) or not raw:
            raise self.fail("fmus", "must map instance names to FMUs (at least one)")
        result = {}
        for instance, spec in raw.items():
            where = f"fmus.{instance}"
            if not isinstance(instance, str) or not re.fullmatch(r"[A-Za-z_]\w*", instance):
                raise self.fail(where, "an instance name must be an identifier (letters, digits, '_')")
            self.keys(spec, ("component", "path", "parameters", "interface", "run_as", "solver", "fmi"), where)
            if ("component" in spec) == ("path" in spec):
                raise self.fail(where, "give exactly one of 'component' (one of this project's FMUs) or 'path'")
            component = path = None
            if "component" in spec:
                component = self.text(spec["component"], f"{where}.component", COMPONENTS)
            else:
                path = resolved(self.path.parent / self.text(spec["path"], f"{where}.path"))
            interface = spec.get("interface")
            if interface is not None:
                interface = self.text(interface, f"{where}.interface")
                if interface not in COMPONENTS:
                    if not interface.endswith(".fmu"):
                        raise self.fail(f"{where}.interface", f"must be one of {', '.join(COMPONENTS)} or an FMU path, "
                                                              f"not {quote(interface)}{suggest(interface, COMPONENTS)}")  # fmt: skip
                    interface = resolved(self.path.parent / interface)
            fmi = 2
            if spec.get("fmi") is not None:
                if component is None:
                    raise self.fail(f"{where}.fmi", "names the FMI version a component is built for; an FMU file "
                                                    "says its own (its model description's fmiVersion)")  # fmt: skip
                fmi = self.integer(spec["fmi"], f"{where}.fmi", minimum=min(FMI_VERSIONS), maximum=max(FMI_VERSIONS))
            run_as = None if spec.get("run_as") is None else self.text(spec["run_as"], f"{where}.run_as", RUN_AS)
            integration = None if spec.get("solver") is None else self.integration(spec["solver"], f"{where}.solver")
            if integration is not None and run_as == "co-simulation":
                raise self.fail(f"{where}.solver", "integrates a Model Exchange FMU; this one runs as co-simulation")
            result[instance] = FmuRef(component, path, self.instance_parameters(spec.get("parameters"),
                                                                                f"{where}.parameters"), interface,
                                      run_as, integration, fmi)  # fmt: skip
        return result

    def integration(self, raw: Any, where: str) -> Integration:
        """``solver: {method: cvode|euler, step, tolerance, max_step}`` of a Model Exchange FMU."""
        self.keys(raw, ("method", "step", "tolerance", "max_step"), where)
        method = self.text(raw.get("method", "cvode"), f"{where}.method", INTEGRATORS)
        for key in (("tolerance", "max_step") if method == "euler" else ("step",)):
            if raw.get(key) is not None:
                raise self.fail(f"{where}.{key}", f"is not a setting of {method} (euler takes step; cvode takes "
                                                  f"tolerance and max_step)")  # fmt: skip
        step, tolerance, max_step = (None if raw.get(key) is None else self.number(raw[key], f"{where}.{key}", positive=True)
                                     for key in ("step", "tolerance", "max_step"))  # fmt: skip
        if tolerance is not None and tolerance >= 1.0:
            raise self.fail(f"{where}.tolerance", f"is a relative tolerance, below 1, not {tolerance:g}")
        return Integration(method, step, tolerance, max_step)

    def connections(self, raw: Any, fmus: dict) -> tuple[Connection, ...]:
        if not isinstance(raw, list):
            raise self.fail("connections", "must be a list of 'source.output -> target.input'")
        result = []
        for i, text in enumerate(raw):
            where = f"connections[{i + 1}]"
            match = _CONNECTION.match(text) if isinstance(text, str) else None
            if not match:
                raise self.fail(where, f"must read 'source.output -> target.input', not {quote(text)}")
            for key in ("src", "dst"):
                if match[key] not in fmus:
                    raise self.fail(where, f"{quote(text)}: no FMU instance {quote(match[key])}{suggest(match[key], list(fmus))}")
            result.append(Connection(Signal(match["src"], match["out"]), Signal(match["dst"], match["inp"]), text.strip()))
        return tuple(result)

    def record(self, raw: Any, fmus: dict) -> tuple[Signal, ...]:
        if not isinstance(raw, list):
            raise self.fail("record", "must be a list of 'instance.variable'")
        signals = tuple(self.signal(v, f"record[{i + 1}]") for i, v in enumerate(raw))
        for i, s in enumerate(signals):
            if s.instance not in fmus:
                raise self.fail(f"record[{i + 1}]", f"no FMU instance {quote(s.instance)}{suggest(s.instance, list(fmus))}")
        return signals

    def metrics(self, raw: Any, fmus: dict, start: float, stop: float) -> MetricsSpec:
        self.keys(raw, ("window", "force", "position", "velocity", "intention", "estimate", "omega", "outside",
                        "safety"), "metrics", required=("force", "position", "velocity", "intention"))  # fmt: skip
        window = raw.get("window", [start + 5.0, stop] if stop - start > 5.0 else [start, stop])
        if not (isinstance(window, list) and len(window) == 2):
            raise self.fail("metrics.window", "must be [t0, t1]")
        t0, t1 = (self.number(v, f"metrics.window[{i + 1}]") for i, v in enumerate(window))
        if not t0 < t1:
            raise self.fail("metrics.window", f"t0 must be before t1, got [{t0:g}, {t1:g}]")
        signals = {}
        for key in ("force", "position", "velocity", "intention", "estimate", "outside"):
            if raw.get(key) is not None:
                signals[key] = self.signal(raw[key], f"metrics.{key}")
                if signals[key].instance not in fmus:
                    raise self.fail(f"metrics.{key}", f"no FMU instance {quote(signals[key].instance)}")
        omega = self.number(raw["omega"], "metrics.omega", positive=True) if raw.get("omega") is not None else None
        safety = raw.get("safety") or {}
        self.keys(safety, ("max_force", "max_power"), "metrics.safety")
        limits = {key: self.number(safety.get(key, getattr(MetricsSpec, key)), f"metrics.safety.{key}", positive=True)
                  for key in ("max_force", "max_power")}  # fmt: skip
        return MetricsSpec((t0, t1), signals["force"], signals["position"], signals["velocity"], signals["intention"],
                           signals.get("estimate"), omega, signals.get("outside"), **limits)  # fmt: skip

    def phases(self, raw: Any, fmus: dict, stop: float, start: float, step: float) -> tuple[Phase, ...]:
        if raw is None:
            return (SimulatePhase("run", {}, (Run("", {}),), None, None, "estimator"),)
        if not isinstance(raw, list) or not raw:
            raise self.fail("phases", "must be a list of phases")
        result: list[Phase] = []
        names: dict[str, Phase] = {}
        for i, spec in enumerate(raw):
            where = f"phases[{i + 1}]"
            if not isinstance(spec, dict):
                raise self.fail(where, "must be a mapping")
            name = self.name(spec.get("name"), f"{where}.name")  # it names the phase's files
            where = f"phases.{name}"
            if name in names:
                raise self.fail(where, "two phases have this name")
            kind = self.text(spec.get("kind", "simulate"), f"{where}.kind", PHASE_KINDS)
            phase = self.simulate(spec, where, fmus, names, start, step) if kind == "simulate" else \
                self.fit(spec, where, names)  # fmt: skip
            names[name] = phase
            result.append(phase)
        return tuple(result)

    def simulate(self, spec: dict, where: str, fmus: dict, earlier: dict, start: float, step: float) -> SimulatePhase:
        self.keys(spec, ("name", "kind", "parameters", "runs", "stop", "network_from", "network", "network_instance"),
                  where)  # fmt: skip
        parameters = self.parameters(spec.get("parameters"), f"{where}.parameters", fmus)
        runs_raw = spec.get("runs")
        runs = [Run("", {})]
        if runs_raw is not None:
            if not isinstance(runs_raw, list) or not runs_raw:
                raise self.fail(f"{where}.runs", "must be a list of runs")
            runs = []
            for j, run in enumerate(runs_raw):
                rwhere = f"{where}.runs[{j + 1}]"
                self.keys(run, ("name", "parameters"), rwhere, required=("name",))
                run_name = self.name(run["name"], f"{rwhere}.name")  # it names the run's files
                if any(r.name == run_name for r in runs):
                    raise self.fail(rwhere, f"two runs are named {quote(run_name)}")
                runs.append(Run(run_name, self.parameters(run.get("parameters"), f"{rwhere}.parameters", fmus)))
        phase_stop = None
        if spec.get("stop") is not None:
            phase_stop = self.number(spec["stop"], f"{where}.stop")
            if phase_stop <= start:
                raise self.fail(f"{where}.stop", f"must be after start ({start:g}), not {phase_stop:g}")
            try:
                steps_between(start, phase_stop, step, self.limits.max_steps)
            except ValueError as error:
                raise self.fail(f"{where}.stop", str(error)) from None
        network_from = spec.get("network_from")
        network_file = None
        if network_from is not None:
            network_from = self.text(network_from, f"{where}.network_from")
            if "/" in network_from:  # SCENARIO/FIT: what another scenario's fit wrote under the results root
                network_file = self.network_of(network_from, f"{where}.network_from")
                network_from = None
            elif not isinstance(earlier.get(network_from), FitPhase):
                fits = [n for n, p in earlier.items() if isinstance(p, FitPhase)]
                raise self.fail(f"{where}.network_from", f"no earlier fit phase {quote(network_from)} gives a network"
                                                         f"{suggest(network_from, fits)}; or name another scenario's "
                                                         "fit as SCENARIO/FIT")  # fmt: skip
        if spec.get("network") is not None:
            if spec.get("network_from") is not None:
                raise self.fail(f"{where}.network", "give either 'network' (a file) or 'network_from' (a fit phase)")
            network_file = resolved(self.path.parent / self.text(spec["network"], f"{where}.network"))
            self.check_network(network_file, f"{where}.network")
        instance = self.text(spec.get("network_instance", "estimator"), f"{where}.network_instance")
        if (network_from is not None or network_file is not None) and instance not in fmus:
            raise self.fail(f"{where}.network_instance", f"no FMU instance {quote(instance)}{suggest(instance, list(fmus))}")
        return SimulatePhase(spec["name"], parameters, tuple(runs), phase_stop, network_from, instance, network_file)

    def check_network(self, path: Path, where: str) -> None:
        from components.limb_model import load_estimator_model
        from components.rbf import NetworkFileError

        try:
            load_estimator_model(path)
        except NetworkFileError as error:
            raise self.fail(where, str(error)) from None

    def network_of(self, reference: str, where: str) -> Path:
        """``SCENARIO/FIT``: the network the fit phase FIT of the scenario named SCENARIO wrote into its results folder
        under the results root; a missing one says which scenario makes it and where it was looked for."""
        scenario_name, _, fit_name = reference.partition("/")
        for part in (scenario_name, fit_name):
            if name_problem(part) or "/" in fit_name:
                raise self.fail(where, f"must be a fit phase of this scenario, or SCENARIO/FIT, not {quote(reference)}")
        path = resolved(self.results / scenario_name / f"{fit_name}.npz")
        if not path.is_file():
            maker = _scenario_named(scenario_name, self.path)
            how = f"run {maker} first" if maker else f"run the scenario named {quote(scenario_name)} first"
            raise self.fail(where, f"{how} (with the same --results): its fit phase {quote(fit_name)} writes the "
                                   f"network this needs, {path}")  # fmt: skip
        self.check_network(path, where)
        return path

    def fit(self, spec: dict, where: str, earlier: dict) -> FitPhase:
        allowed = ("name", "kind", "model", "data", "inputs", "target", "target_derivatives", "nodes_per_input",
                   "width_scale", "margin", "method", "ridge", "epochs", "target_mse", "decimate", "skip")  # fmt: skip
        self.keys(spec, allowed, where, required=("data", "inputs", "target"))
        model = self.text(spec.get("model", "network"), f"{where}.model", ("network", "limb"))
        data = spec["data"]
        data = [data] if isinstance(data, str) else data
        if not isinstance(data, list) or not data:
            raise self.fail(f"{where}.data", "must name the simulate phase(s) whose records train the network")
        for j, name in enumerate(data):
            name = self.text(name, f"{where}.data[{j + 1}]")
            if not isinstance(earlier.get(name), SimulatePhase):
                sims = [n for n, p in earlier.items() if isinstance(p, SimulatePhase)]
                raise self.fail(f"{where}.data[{j + 1}]", f"no earlier simulate phase {quote(name)}{suggest(str(name), sims)}")
        from components.rbf import KNOWN_INPUTS

        known = LIMB_FIT_INPUTS if model == "limb" else KNOWN_INPUTS
        inputs_raw = spec["inputs"]
        if not isinstance(inputs_raw, dict) or not inputs_raw:
            raise self.fail(f"{where}.inputs", f"must map the {model}'s inputs ({', '.join(known)}) to recorded "
                                               "signals")  # fmt: skip
        inputs = {}
        for key, value in inputs_raw.items():
            if key not in known:
                raise self.fail(f"{where}.inputs.{key}", f"unknown {model} input{suggest(str(key), known)}")
            inputs[key] = self.signal(value, f"{where}.inputs.{key}")
        derivatives = None
        if model == "limb":
            missing = [k for k in LIMB_FIT_INPUTS if k not in inputs]
            if missing:
                raise self.fail(f"{where}.inputs", f"a limb fit needs the signals {', '.join(LIMB_FIT_INPUTS)}; "
                                                   f"missing {', '.join(missing)}")  # fmt: skip
            raw = spec.get("target_derivatives")
            if not isinstance(raw, list) or len(raw) != 2:
                raise self.fail(f"{where}.target_derivatives", "a limb fit needs the intention's velocity and "
                                                               "acceleration: [SIGNAL, SIGNAL]")  # fmt: skip
            derivatives = tuple(self.signal(v, f"{where}.target_derivatives[{i + 1}]") for i, v in enumerate(raw))
        elif spec.get("target_derivatives") is not None:
            raise self.fail(f"{where}.target_derivatives", "only a fit with 'model: limb' reads the intention's "
                                                           "derivatives")  # fmt: skip
        method = self.text(spec.get("method", "least_squares"), f"{where}.method", ("least_squares", "gradient"))
        if model == "limb" and method != "least_squares":
            raise self.fail(f"{where}.method", "a limb fit is one bounded least-squares solve: 'least_squares'")
        return FitPhase(
            spec["name"], tuple(str(d) for d in data), inputs, self.signal(spec["target"], f"{where}.target"),
            self.integer(spec.get("nodes_per_input", 7), f"{where}.nodes_per_input", minimum=2),
            self.number(spec.get("width_scale", 1.0), f"{where}.width_scale", positive=True),
            self.number(spec.get("margin", 0.05), f"{where}.margin", minimum=0.0),
            method,
            self.number(spec.get("ridge", 1e-10), f"{where}.ridge", minimum=0.0),
            self.integer(spec.get("epochs", 1000), f"{where}.epochs"),
            self.number(spec.get("target_mse", 1e-8), f"{where}.target_mse", positive=True),
            self.integer(spec.get("decimate", 1), f"{where}.decimate"),
            self.number(spec.get("skip", 0.0), f"{where}.skip", minimum=0.0),
            model, derivatives,
        )  # fmt: skip

    def report(self, raw: Any, phases: tuple[Phase, ...]) -> Report:
        if raw is None:
            return Report(None, None, None, {})
        self.keys(raw, ("impedance", "proposed", "proposed_adaptive", "cases", "figures", "paper_figures"), "report")
        simulates = [p.name for p in phases if isinstance(p, SimulatePhase)]
        chosen = {}
        for key in ("impedance", "proposed", "proposed_adaptive"):
            if raw.get(key) is not None:
                chosen[key] = self.text(raw[key], f"report.{key}")
                if chosen[key] not in simulates:
                    raise self.fail(f"report.{key}", f"no simulate phase {quote(chosen[key])}{suggest(chosen[key], simulates)}")
        cases = {}
        raw_cases = raw.get("cases") or {}
        if not isinstance(raw_cases, dict):
            raise self.fail("report.cases", "must map case names to {impedance: PHASE, proposed: PHASE}")
        for case, pair in raw_cases.items():
            where = f"report.cases.{case}"
            self.name(case, where)
            self.keys(pair, ("impedance", "proposed"), where, required=("impedance", "proposed"))
            for key in ("impedance", "proposed"):
                phase = self.text(pair[key], f"{where}.{key}")
                if phase not in simulates:
                    raise self.fail(f"{where}.{key}", f"no simulate phase {quote(phase)}{suggest(phase, simulates)}")
            cases[case] = (pair["impedance"], pair["proposed"])
        figures = raw.get("figures") or {}
        if not isinstance(figures, dict):
            raise self.fail("report.figures", "must map figure kinds to file names")
        for key, value in figures.items():
            if key not in FIGURES:
                raise self.fail(f"report.figures.{key}", f"unknown figure{suggest(str(key), list(FIGURES))}")
            if not isinstance(value, str) or not value.endswith(".png") or name_problem(value):
                raise self.fail(f"report.figures.{key}", f"must be a PNG file name ({_NAME_RULE}), not {quote(value)}")
        paper = raw.get("paper_figures") or {}
        if not isinstance(paper, dict):
            raise self.fail("report.paper_figures", "must map figure kinds to the paper's figure (or null)")
        for key, value in paper.items():
            if key not in FIGURES:
                raise self.fail(f"report.paper_figures.{key}", f"unknown figure{suggest(str(key), list(FIGURES))}")
            if value is not None and (not isinstance(value, str) or not 0 < len(value) <= 40):
                raise self.fail(f"report.paper_figures.{key}", f"must be a figure's name ('Fig. 7') or null, not "
                                                               f"{quote(value)}")  # fmt: skip
        return Report(chosen.get("impedance"), chosen.get("proposed"), chosen.get("proposed_adaptive"), dict(figures),
                      dict(paper), cases)


def _scenario_named(name: str, near: Path) -> Path | None:
    """A scenario file named ``name`` in the folders around ``near`` (its own, and up to two above), or None."""
    pattern = re.compile(rf"^name:\s*['\"]?{re.escape(name)}['\"]?\s*$", re.MULTILINE)
    folder = resolved(near).parent
    for root in (folder, folder.parent, folder.parent.parent):
        for candidate in sorted(root.glob("*.yaml")):
            try:
                if candidate.stat().st_size < limit_values.MAX_YAML_BYTES and pattern.search(candidate.read_text()):
                    return candidate
            except (OSError, UnicodeDecodeError):
                continue
    return None


def _join(where: str, key: str) -> str:
    return f"{where}.{key}" if where else key


def _numbers_only(value: list) -> bool:
    """A non-empty list of numbers, or of such lists (not booleans)."""
    return bool(value) and all(_numbers_only(v) if isinstance(v, list) else
                               isinstance(v, (int, float)) and not isinstance(v, bool) for v in value)  # fmt: skip
