"""The declaration of a scenario file: every key with its type, unit, range, default and description, once.

The loader validates the merged mapping of a scenario with these models (pydantic, strict: no number from a
string, no boolean for a number), :mod:`orchestrator.scenario.checks` then checks what one field cannot say alone
(an instance a connection names, a phase an earlier one must be), and :mod:`orchestrator.scenario.json_schema` writes the same
models as the JSON Schema editors read. ``scenarios/README.md`` renders the descriptions. A unit is given in
``json_schema_extra`` as ``unit`` (an annotation JSON Schema passes through) and at the end of the description.
"""

from __future__ import annotations

from typing import Annotated, Any, Literal, Union

from pydantic import (
    BeforeValidator,
    ConfigDict,
    Discriminator,
    Field,
    PlainValidator,
    StringConstraints,
    Tag,
    WithJsonSchema,
)

from orchestrator.core import limits as limit_values
from orchestrator.scenario.declared_types import (
    CONNECTION_PATTERN,
    PNG_PATTERN,
    WHOLE,
    Count,
    Declared,
    Identifier,
    InstanceParameters,
    Name,
    NotNegative,
    Number,
    Parameters,
    Positive,
    Signal,
    Text,
    check_parameter,
    unit,
)
from orchestrator.scenario.types import ALGORITHMS, COMPONENTS, FIGURES, INTEGRATORS, RUN_AS


class Solver(Declared):
    """How the master integrates a Model Exchange FMU between communication points."""

    method: Literal[INTEGRATORS] = Field(
        "cvode", description="fmpy's CVode (BDF, variable step, state events) or its fixed-step forward Euler"
    )
    step: Positive | None = unit(
        "euler: the integration step; the communication step a whole multiple of it (default: one communication step)",
        "s",
        default=None,
    )
    tolerance: Annotated[float, Field(gt=0.0, lt=1.0, allow_inf_nan=False)] | None = Field(
        None, description="cvode: the relative tolerance, below 1 (default 1e-5)"
    )
    max_step: Positive | None = unit(
        "cvode: the largest internal step (default: a fiftieth of the run)", "s", default=None
    )


class Fmu(Declared):
    """An FMU instance: one of this project's components (built when missing or stale), or an FMU file."""

    component: Literal[COMPONENTS] | None = Field(
        None, description="one of this project's FMUs (exactly one of component and path)"
    )
    path: Text | None = Field(
        None,
        description="an FMU file, relative to the scenario file: any FMI 2.0 or 3.0 "
        "FMU, co-simulation or Model Exchange",
    )
    parameters: Parameters | None = Field(None, description="variable name → start value")
    interface: Text | None = Field(
        None,
        description="a component, or an FMU file, whose inputs and outputs this FMU must offer (checked, for swaps)",
    )
    run_as: Literal[RUN_AS] | None = Field(
        None, description="the FMI interface (default: co-simulation when the FMU has it)"
    )
    solver: Solver | None = Field(None, description="a Model Exchange FMU's integrator")
    fmi: Annotated[int, Field(ge=2, le=3), WHOLE] | None = Field(
        None, description="the FMI version a component is built for (default 2)"
    )


class RealTime(Declared):
    """Pace every run's steps to the wall clock (orchestrator.core.pacing); absent: as fast as the machine allows."""

    factor: Annotated[float, Field(gt=0.0, le=1e6, allow_inf_nan=False)] = Field(
        1.0, description="simulated seconds per wall-clock second (1: real time)"
    )
    strict: bool = Field(
        False,
        description="a missed deadline is a fault that stops the run (default: counted, "
        "and said in one line at the end)",
    )


EventValue = Annotated[
    Any,
    PlainValidator(check_parameter),
    WithJsonSchema(
        {
            "anyOf": [{"type": "number"}, {"type": "boolean"}, {"type": "string"}],
            "description": "a number, a boolean or a text, of the variable's FMI type; override: also 'hold'",
        }
    ),
]
SignalValues = Annotated[dict[Signal, EventValue], Field(min_length=1)]


class SetEvent(Declared):
    """Set an input no connection feeds, or a tunable parameter, before the step from ``at``."""

    at: Number = unit("when: the first communication point at or after it", "s")
    set: SignalValues = Field(description="'instance.variable' → its new value")


class OverrideEvent(Declared):
    """Force what a connected input receives over [from, to), then give it its connection back."""

    model_config = ConfigDict(populate_by_name=True)
    start: Number = unit("from this communication point", "s", alias="from")
    to: Number = unit("until this one (the connection's value from here on)", "s")
    override: SignalValues = Field(
        description="'instance.input' → the value it receives, or 'hold': the last "
        "value before 'from' (a sensor that drops out)"
    )


class RampEvent(Declared):
    """Move an input no connection feeds, or a tunable parameter, linearly over [from, to], then keep it there."""

    model_config = ConfigDict(populate_by_name=True)
    start: Number = unit("its first value at this point", "s", alias="from")
    to: Number = unit("its last value at this point, and from then on", "s")
    ramp: Annotated[dict[Signal, Annotated[list[Number], Field(min_length=2, max_length=2)]], Field(min_length=1)] = (
        Field(description="'instance.variable' → [value at 'from', value at 'to'] (a Real)")
    )


def _event_kind(value: Any) -> str | None:
    """An event's form, by the key that says what it does."""
    if isinstance(value, dict):
        for key in ("set", "override", "ramp"):
            if key in value:
                return key
    return None


Event = Annotated[
    Union[
        Annotated[SetEvent, Tag("set")], Annotated[OverrideEvent, Tag("override")], Annotated[RampEvent, Tag("ramp")]
    ],
    Discriminator(_event_kind),
]


class RunSpec(Declared):
    """One simulation of a phase."""

    name: Name = Field(description="names the run's files (PHASE-NAME.csv)")
    parameters: InstanceParameters | None = Field(None, description="instance → {variable: value}, over the phase's")


def _one_or_more(value: Any) -> Any:
    return [value] if isinstance(value, str) else value


class SimulatePhase(Declared):
    """Runs of the system; the default kind of phase."""

    name: Name = Field(description="names the phase's files")
    kind: Literal["simulate"] = "simulate"
    parameters: InstanceParameters | None = Field(
        None, description="instance → {variable: value}, over the instances' own"
    )
    runs: Annotated[list[RunSpec], Field(min_length=1)] | None = Field(
        None, description="the runs, each over the phase's parameters"
    )
    stop: Number | None = unit("when the phase's runs stop (default: the scenario's stop)", "s", default=None)
    network_from: Text | None = Field(
        None,
        description="a fit phase before this one, or another scenario's as "
        "SCENARIO/FIT: the network the estimator loads",
    )
    network: Text | None = Field(None, description="or a network file trained before (relative to the scenario)")
    network_instance: Text = Field("estimator", description="the instance that loads the network")
    events: list[Event] | None = Field(
        None, description="the phase's own events, in place of the scenario's ([]: none)"
    )


class FitPhase(Declared):
    """The fit of the RBF network (eqs. 10-12) or, with model: limb, the identification of the limb of eq. (8)."""

    name: Name = Field(description="names the phase's files (NAME.npz, NAME.json)")
    kind: Literal["fit"]
    model: Literal["network", "limb"] = Field("network", description="the paper's RBF network, or the limb model")
    data: Annotated[
        list[Text],
        BeforeValidator(_one_or_more),
        Field(min_length=1),
        WithJsonSchema(
            {
                "anyOf": [
                    {"type": "string", "minLength": 1},
                    {"type": "array", "items": {"type": "string", "minLength": 1}, "minItems": 1},
                ]
            }
        ),
    ] = Field(description="the simulate phase(s) whose records train it")
    inputs: Annotated[dict[str, Signal], Field(min_length=1)] = Field(
        description="input → recorded signal: f, x, x_dot (network); f, x, x_dot, x_ddot (limb)",
        json_schema_extra={"propertyNames": {"enum": ["f", "x", "x_dot", "x_ddot"]}},
    )
    target: Signal = Field(description="the recorded intention x_Hd")
    target_derivatives: Annotated[list[Signal], Field(min_length=2, max_length=2)] | None = Field(
        None, description="limb: the intention's velocity and acceleration"
    )
    nodes_per_input: Annotated[int, Field(ge=2, le=limit_values.FMI_INTEGER[1]), WHOLE] = Field(
        7, description="Gaussians per input (limb: of the stiffness K_H(x))"
    )
    width_scale: Annotated[float, Field(ge=1e-6, le=1e6, allow_inf_nan=False)] = Field(
        1.0, description="the Gaussians' width over their spacing"
    )
    margin: NotNegative = Field(0.05, description="the grid's margin beyond the data, a fraction of its range")
    method: Literal["least_squares", "gradient"] = Field("least_squares", description="the fit's method")
    ridge: NotNegative = Field(1e-10, description="least_squares: the ridge term")
    epochs: Count = Field(1000, description="gradient: the passes over the data")
    target_mse: Positive = unit("gradient: the error it stops at", "m2", default=1e-8)
    decimate: Count = Field(1, description="every how many samples train")
    skip: NotNegative = unit("left out at the start of each run", "s", default=0.0)


def _kind(value: Any) -> str | None:
    """A phase's kind (simulate when it has none); a kind that is not text is a tag no phase has."""
    if not isinstance(value, dict):
        return None
    kind = value.get("kind", "simulate")
    return kind if isinstance(kind, str) else repr(kind)


#: the phase models by their ``kind``
PHASE_MODELS = {"simulate": SimulatePhase, "fit": FitPhase}
Phase = Annotated[
    Union[Annotated[SimulatePhase, Tag("simulate")], Annotated[FitPhase, Tag("fit")]], Discriminator(_kind)
]


class Safety(Declared):
    """The limits every run's peak force and power are checked against."""

    max_force: Positive = unit("the force limit (ISO/TS 15066, hand, quasi-static contact)", "N", default=140.0)
    max_power: Positive = unit("the power limit (ISO 10218-1:2011, 5.10.5)", "W", default=80.0)


class Metrics(Declared):
    """The recorded signals the metrics read, and the window they are taken over."""

    window: Annotated[list[Number], Field(min_length=2, max_length=2)] = unit(
        "[t0, t1] (default: from 5 s after the start to the stop, or the whole run if shorter)", "s", default=None
    )
    force: Signal = Field(description="the interaction force along the axis")
    position: Signal = Field(description="the position along the axis")
    velocity: Signal = Field(description="the velocity along the axis")
    intention: Signal = Field(description="the human's intended position x_Hd")
    estimate: Signal | None = Field(None, description="the estimated intention x̂_Hd")
    outside: Signal | None = Field(None, description="the estimator's flag: 1 while outside its trained region")
    omega: Positive | None = unit(
        "the frequency of the lag fit (default: the intention's dominant one)", "rad/s", default=None
    )
    safety: Safety | None = None


class Case(Declared):
    """A further comparison, measured as the report's own."""

    impedance: Text = Field(description="the simulate phase of the impedance baseline")
    proposed: Text = Field(description="the simulate phase of the proposed method")


FigureKind = Literal[tuple(FIGURES)]


class Report(Declared):
    """Which phases the metrics compare, and the figures."""

    impedance: Text | None = Field(None, description="the simulate phase of the impedance baseline")
    proposed: Text | None = Field(None, description="the simulate phase of the proposed method")
    proposed_adaptive: Text | None = Field(None, description="the proposed method adapting online (eqs. 17-18)")
    cases: dict[Name, Case] | None = Field(None, description="further comparisons: NAME → {impedance, proposed}")
    figures: dict[FigureKind, Annotated[str, StringConstraints(pattern=PNG_PATTERN)]] | None = Field(
        None, description="figure kind → its PNG file name"
    )
    paper_figures: dict[FigureKind, Annotated[str, StringConstraints(min_length=1, max_length=40)] | None] | None = (
        Field(None, description="figure kind → the paper's figure it reproduces ('Fig. 7'), cited in its title")
    )


class Limits(Declared):
    """What one run may ask for, raised for a scenario that needs more."""

    max_steps: Annotated[int, Field(ge=1, le=10**15), WHOLE] = Field(
        limit_values.MAX_STEPS, description="steps of one run"
    )
    max_recorded_values: Annotated[int, Field(ge=1, le=10**15), WHOLE] = Field(
        limit_values.MAX_RECORDED_VALUES, description="samples × signals of one run"
    )
    max_fmu_bytes: Annotated[int, Field(ge=1, le=10**15), WHOLE] = unit(
        "an FMU archive, uncompressed", "B", default=limit_values.MAX_FMU_BYTES
    )
    max_fmu_entries: Annotated[int, Field(ge=1, le=10**15), WHOLE] = Field(
        limit_values.MAX_FMU_ENTRIES, description="entries of an FMU archive"
    )


class LoopSolving(Declared):
    """Solve the algebraic loops of the connections at each communication point (opt-in; absent: refused)."""

    tolerance: Annotated[float, Field(gt=0.0, lt=1.0, allow_inf_nan=False)] = Field(
        1e-10,
        description="an iteration ends the loop's solution when every input of the loop moves by at most this, "
        "relative to its value (absolute below 1), and equals its source output as closely",
    )
    max_iterations: Annotated[int, Field(ge=1, le=10**6), WHOLE] = Field(
        100,
        description="fixed-point iterations at one communication point before the run stops with a fault naming "
        "the loop",
    )


class ScenarioFile(Declared):
    """A scenario: FMU instances, their wiring, the time grid, what is recorded, the phases and the report."""

    name: Name = Field(description="names the results folder, results/NAME")
    description: str = Field("", description="what the scenario is for")
    extends: Text | None = Field(
        None,
        description="a scenario file this one builds on: mappings merged key by key, "
        "lists replaced, phases merged by name",
    )
    step: Positive = unit("the fixed communication step; it divides the interval", "s")
    start: Number = unit("the start time", "s", default=0.0)
    stop: Number = unit("the stop time", "s")
    algorithm: Literal[ALGORITHMS] = Field(
        "gauss-seidel", description="gauss-seidel (feedthrough chains without delay) or jacobi (a step of delay)"
    )
    order: list[Text] | None = Field(
        None, description="the instances in the Gauss-Seidel sweep's order (default: from the connection graph)"
    )
    algebraic_loops: LoopSolving | None = Field(
        None,
        description="solve each algebraic loop (outputs that depend on themselves through the connections and "
        "the FMUs' direct feedthrough) by fixed-point iteration at every communication point, from "
        "the point before (the first from the start values); absent: such a loop is refused. "
        "Gauss-Seidel without 'order' only",
    )
    fmus: Annotated[dict[Identifier, Fmu], Field(min_length=1)] = Field(description="instance name → its FMU")
    connections: list[Annotated[str, StringConstraints(pattern=CONNECTION_PATTERN)]] = Field(
        description="'source.output -> target.input', one source per input, of any FMI type (scenarios/README.md, "
        "FMUs of your own, has the conversions); an array's whole name stands for its elements"
    )
    record: list[Signal] = Field([], description="the signals written to each run's CSV file")
    record_every: Count = Field(1, description="every how many steps a row is recorded")
    metrics: Metrics | None = None
    phases: Annotated[list[Phase], Field(min_length=1)] | None = Field(
        None, description="simulate and fit phases, in order (default: one simulation)"
    )
    report: Report | None = None
    limits: Limits | None = None
    realtime: RealTime | None = None
    events: list[Event] | None = Field(
        None,
        description="changes the master makes in every run of a phase without events of its own, in order: "
        "{at, set}, {from, to, override}, {from, to, ramp}; each within every such phase's stop",
    )


#: the models whose mappings an ``extends`` merges key by key (a file that extends another may give them in part)
MERGED = (ScenarioFile, Fmu, Solver, Metrics, Safety, Report, Case, Limits, LoopSolving, RealTime)
